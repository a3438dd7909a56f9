# One image for every role of the fleet: router, world, robot, view (the same `swarm` CLI).
FROM python:3.11-slim
ENV PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 \
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 MPLCONFIGDIR=/tmp/matplotlib
WORKDIR /app
# the dependencies first, from pyproject.toml alone: editing the code does not reinstall them
COPY pyproject.toml ./
# What is never loaded goes: PyBullet's bundled models and examples (pybullet_data ~145 MB,
# pybullet_envs/_examples/_robots ~10 MB: the world builds its own bodies), the libraries' own test
# suites (~130 MB: pandas, scipy, statsmodels, numpy, sklearn, ...), and huggingface_hub and
# hf-xet (pgmpy loads them only to download example models). The import check below fails the
# build if something the fleet loads went missing.
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && pip uninstall -y -q huggingface_hub hf-xet \
    && python -c "import pathlib, shutil, sysconfig; site = pathlib.Path(sysconfig.get_paths()['purelib']); \
[shutil.rmtree(site / d, ignore_errors=True) for d in ('pybullet_data', 'pybullet_envs', 'pybullet_examples', 'pybullet_robots')]; \
[shutil.rmtree(t, ignore_errors=True) for t in list(site.rglob('tests')) if t.is_dir()]"
COPY README.md ./
COPY swarm ./swarm
COPY world ./world
COPY configs ./configs
RUN pip install --no-deps . && useradd --uid 1000 --create-home swarm \
    && python -c "import swarm.cli, swarm.view.server, world.sim, swarm.robot.learning, swarm.skill.manager, swarm.imitation.imitator; \
from swarm.affordance import network; import pgmpy.causal_discovery, pgmpy.structure_score, pgmpy.models, pgmpy.parameter_estimator, sklearn.tree, scipy.optimize"
# not root: files written to a mounted runs/ belong to the user compose names (UID:GID, default 1000)
USER swarm
ENTRYPOINT ["swarm"]
CMD ["--help"]
