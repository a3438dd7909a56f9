# One image for every role of the fleet: router, world, robot (same `swarm` CLI).
FROM python:3.11-slim
ENV PYTHONUNBUFFERED=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
WORKDIR /app
COPY pyproject.toml README.md ./
COPY swarm ./swarm
COPY world ./world
COPY configs ./configs
RUN pip install --no-cache-dir .
ENTRYPOINT ["swarm"]
CMD ["--help"]
