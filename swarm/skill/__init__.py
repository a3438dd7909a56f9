"""Skill layer (§6, §7.3): skills learned by motor babbling, as pure code.

| module       | thesis                       | what                                                   |
|--------------|------------------------------|--------------------------------------------------------|
| functions.py | §6.1.3, §6.2, Def. 6.1-6.5   | factored perception, extraction/control/error          |
|              |                              | functions, skills, progress function, C_s/C_a          |
| manager.py   | §6.2.1, Eq. 6.6, Eq. 6.7     | skill generation, ranking, reliability, binding        |
| models.py    | §6.2.2, Def. 6.6, Eq. 6.8    | polynomial (early stopping) and RBF models, manager    |
| minimizer.py | §6.2.3, Eq. 6.9-6.13         | error minimizer: coarse grid + COBYLA under a budget   |
| diffdrive.py | (test bed)                   | a kinematic differential-drive robot among objects     |
| layer.py     | §6.1                         | the skill layer: exploration and exploitation modes    |
| config.py    | §6.3, §7.3                   | the layer's parameters                                 |

No zenoh, no pybullet, no clock, no files: data and a numpy Generator in, data out.
"""
