# Demo image: the project with its sample tours, serving the API (8000) and the viewer (8080).
#
# Safe by default: it runs as an unprivileged user and serves behind tokens. Give them with
# -e SEMANTIC_MAPS_GUIDE_TOKEN=... -e SEMANTIC_MAPS_REVIEWER_TOKEN=...; without them the
# first start generates both into /data/tokens.json and prints them once (docker logs).
#   docker build -t semantic-maps .
#   docker run --rm -p 8000:8000 -p 8080:8080 -v semantic-maps-data:/data semantic-maps
# then open http://localhost:8000/viewer and enter a token.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 SEMANTIC_MAPS_DATA_DIR=/data
WORKDIR /srv/semantic-maps

# opencv-python-headless needs libglib at import time on slim images. Not version-pinned:
# the base image's Debian release fixes it, and its point releases drop old versions.
# hadolint ignore=DL3008
RUN apt-get update && apt-get install -y --no-install-recommends libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

# Dependencies first, in their own layer, pinned by .ci/constraints.txt (pip freeze of the
# tested environment): a change to the source does not reinstall them, and every build
# gets the versions the tests passed with.
COPY pyproject.toml .ci/constraints.txt ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > /tmp/requirements.txt \
    && pip install -r /tmp/requirements.txt -c constraints.txt \
    && rm /tmp/requirements.txt

COPY README.md LICENSE ./
COPY core ./core
COPY app ./app
COPY frontend ./frontend
COPY sample_tours ./sample_tours
COPY docs ./docs
# A regular (non-editable) install, as from the wheel: the sample tours go to
# /usr/local/share/semantic-maps/sample_tours, where core.tours.samples finds them.
RUN pip install --no-deps . && rm -rf build

RUN groupadd --system --gid 10001 semantic \
    && useradd --system --uid 10001 --gid 10001 --create-home --home-dir /home/semantic semantic \
    && mkdir -p /data && chown 10001:10001 /data
VOLUME ["/data"]
USER 10001:10001
# Compile the matcher's numba kernels now, into this user's cache (~/.cache/numba; the
# installed package is read-only to it; -P: the installed package, not ./core): the first
# replay of a container does not wait for them
RUN python -P -c "from itertools import islice; from core.config import EngineConfig; \
from core.mapping.engine import Engine; from core.tours.io import TourReader; \
from core.tours.samples import resolve_tour; tour = TourReader(resolve_tour('stata_floor1')); \
engine = Engine(tour.header, EngineConfig(particles=1)); \
print(sum(len(engine.feed(m)) for m in islice(tour, 1500)), 'nodes: kernels compiled')"

EXPOSE 8000 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]
# Reachable from outside the container, behind tokens (given, or generated at first start).
CMD ["semantic-maps", "serve", "--host", "0.0.0.0", "--port", "8000", "--viser-port", "8080", \
     "--token-file", "/data/tokens.json"]
