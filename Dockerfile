# Demo image: installs the project with its sample tours and runs the main job.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /srv/semantic-maps

# opencv-python-headless needs libglib at import time on slim images
RUN apt-get update && apt-get install -y --no-install-recommends libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

COPY pyproject.toml README.md LICENSE ./
COPY core ./core
COPY app ./app
COPY frontend ./frontend
COPY sample_tours ./sample_tours
COPY docs ./docs
# A regular (non-editable) install, as from the wheel: the sample tours go to
# /usr/local/share/semantic-maps/sample_tours, where core.tours.samples finds them.
RUN pip install . && rm -rf build
EXPOSE 8000 8080
# The main job (the README's first command, without the venv), reachable from outside.
CMD ["semantic-maps", "serve", "--host", "0.0.0.0", "--port", "8000", "--viser-port", "8080"]
