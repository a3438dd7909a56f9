# One image for every role of the fleet: router, world, robot, view (the same `swarm` CLI).
FROM python:3.11-slim
ENV PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 \
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 MPLCONFIGDIR=/tmp/matplotlib
WORKDIR /app
# the dependencies first, from pyproject.toml alone: editing the code does not reinstall them
COPY pyproject.toml ./
# (PyBullet's bundled models, pybullet_data, ~145 MB, are never loaded: the world builds its own)
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && python -c "import pathlib, shutil, sysconfig; shutil.rmtree(pathlib.Path(sysconfig.get_paths()['purelib']) / 'pybullet_data', ignore_errors=True)"
COPY README.md ./
COPY swarm ./swarm
COPY world ./world
COPY configs ./configs
RUN pip install --no-deps . && useradd --uid 1000 --create-home swarm
# not root: files written to a mounted runs/ belong to the user compose names (UID:GID, default 1000)
USER swarm
ENTRYPOINT ["swarm"]
CMD ["--help"]
