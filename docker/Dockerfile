# navrl training image, CPU only (torch's CPU wheel). Build from the repository root:
#   docker build -f docker/Dockerfile -t navrl:cpu .
#   docker run --rm -v $PWD/outputs:/app/outputs navrl:cpu experiment=quick
# Without a registry: a base from Debian's packages (docker/build-base.sh), then
#   podman build --build-arg BASE=localhost/navrl-base:bookworm -f docker/Dockerfile -t navrl:cpu .
# Any image with python 3.11 (`python` and `pip` on PATH) and apt-get works as BASE.
ARG BASE=python:3.11-slim
FROM ${BASE}

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    WANDB_MODE=offline \
    NAVRL_CONF_DIR=/app/conf

# Optional extras of pyproject.toml to install as well, e.g. --build-arg EXTRAS=tensorboard,deploy
ARG EXTRAS=""
ARG UID=1000
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu

# torch.compile (env.compile=true, the default) builds C++ kernels: g++ and the Python headers
# (python:3.11-slim has them, Debian's python3 needs libpython3-dev). tini is PID 1, so that
# `docker stop` / a scheduler's SIGTERM reaches navrl-train, which checkpoints on the way out.
RUN apt-get update \
 && apt-get install -y --no-install-recommends g++ tini \
 && (python -c "import os, sys, sysconfig; \
sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h')))" \
     || apt-get install -y --no-install-recommends libpython3-dev) \
 && rm -rf /var/lib/apt/lists/*

RUN useradd --create-home --uid ${UID} navrl
WORKDIR /app

# A folder of wheels to prefer (pip --find-links; mount it with `build -v`), for machines that reach
# no PyTorch index: e.g. --build-arg TORCH_INDEX=https://pypi.org/simple --build-arg PIP_FIND_LINKS=/wheels
ARG PIP_FIND_LINKS=""
# Dependencies first: this layer is rebuilt only when pyproject.toml changes, not the code.
COPY pyproject.toml README.md ./
RUN pip install --index-url ${TORCH_INDEX} torch==2.13.0 \
 && python -c "import tomllib, sys; p = tomllib.load(open('pyproject.toml', 'rb'))['project']; \
extras = [e for e in sys.argv[1].split(',') if e]; \
print('\n'.join(p['dependencies'] + [d for e in extras for d in p['optional-dependencies'][e]]))" "${EXTRAS}" \
    > /tmp/requirements.txt \
 && pip install -r /tmp/requirements.txt

# The code, installed editable so that conf/ beside it is found.
COPY navrl ./navrl
COPY conf ./conf
RUN pip install --no-deps -e . \
 && mkdir -p outputs multirun wandb \
 && chown -R navrl:navrl outputs multirun wandb

USER navrl
ENTRYPOINT ["/usr/bin/tini", "--", "navrl-train"]
CMD []
