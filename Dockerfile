# Control Lab dashboard: FastAPI + the sims library, SQLite in /data, virtual device.
# Build: docker build -t control-lab .   Run: docker run -p 8000:8000 -v lab-data:/data control-lab
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    CONTROL_LAB_CACHE_DIR=/var/cache/control-lab \
    CONTROL_LAB_FRONTEND=/opt/control-lab/frontend

# numba's kernels compile through llvmlite (its own LLVM); g++ and make build the firmware
# core the virtual device runs (hardware/build/libcontrol_core.so).
RUN apt-get update \
    && apt-get install -y --no-install-recommends g++ make \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/control-lab

# Dependencies first (read from pyproject.toml), so a code change does not re-download them.
COPY pyproject.toml ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt

# The project (what .dockerignore leaves: sims/, app/, hardware/, frontend/, ...).
# `python -m app` runs from this directory, so app/ finds frontend/ beside it; the
# installed copy in site-packages is the same code.
COPY . .
RUN pip install --no-deps . && rm -rf build *.egg-info \
    && make -C hardware lib

RUN useradd --system --create-home --uid 10001 lab \
    && mkdir -p /data "$CONTROL_LAB_CACHE_DIR" \
    && chown lab:lab /data "$CONTROL_LAB_CACHE_DIR"
USER lab

# Compile the numba kernels once into the image's cache, and smoke-test every scenario.
RUN python -c "import sims; [sims.run(s.id, max_points=10) for s in sims.list_scenarios()]"

VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/scenarios', timeout=4)"
CMD ["python", "-m", "app", "--host", "0.0.0.0", "--port", "8000", "--data-dir", "/data"]
