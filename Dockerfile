# camcal's image. The first stage builds the wheel; the second installs only that wheel,
# with the dependencies pinned and hashed in requirements.lock, and runs it as a user
# without privileges. The base is a build argument so that a machine that cannot pull
# python:3.11-slim can build on a Debian bookworm image of its own with python3 and
# python3-venv (tests/packaging/test_container.py makes one with debootstrap).
ARG BASE_IMAGE=python:3.11-slim-bookworm

FROM ${BASE_IMAGE} AS wheel
WORKDIR /src
COPY pyproject.toml README.md ./
COPY app ./app
COPY templates ./templates
COPY static ./static
COPY migrations ./migrations
COPY docs/methods ./docs/methods
RUN python3 -m venv /opt/build \
    && /opt/build/bin/pip wheel --no-cache-dir --no-deps --wheel-dir /dist .

FROM ${BASE_IMAGE}
# WeasyPrint needs Pango, and is only fast with HarfBuzz's subset library
# (libharfbuzz-subset0): ~40 ms a certificate page with it, ~300 ms without.
# postgresql-client gives `camcal backup` its pg_dump, and the prestart its pg_isready.
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz-subset0 fonts-dejavu-core \
        postgresql-client \
    && rm -rf /var/lib/apt/lists/*

COPY requirements.lock /tmp/requirements.lock
RUN python3 -m venv /opt/camcal \
    && /opt/camcal/bin/pip install --no-cache-dir --quiet --require-hashes \
        -r /tmp/requirements.lock \
    && rm /tmp/requirements.lock
COPY --from=wheel /dist/ /tmp/dist/
RUN /opt/camcal/bin/pip install --no-cache-dir --quiet --no-deps /tmp/dist/camcal-*.whl \
    && rm -r /tmp/dist \
    && useradd --system --user-group --home-dir /var/lib/camcal --shell /usr/sbin/nologin camcal \
    && install -d -o camcal -g camcal -m 0750 /var/lib/camcal /var/lib/camcal/keys

# Everything camcal keeps lives in /var/lib/camcal: the SQLite file (when no PostgreSQL is
# configured) and the key directory of certificate signing. Fontconfig's cache goes to
# /tmp rather than into that volume.
ENV PATH=/opt/camcal/bin:$PATH \
    CAMCAL_DATABASE_URL=sqlite:////var/lib/camcal/camcal.db \
    CAMCAL_KEY_DIR=/var/lib/camcal/keys \
    XDG_CACHE_HOME=/tmp/camcal-cache
VOLUME /var/lib/camcal
WORKDIR /var/lib/camcal
USER camcal
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=3s --start-period=20s --retries=5 \
    CMD ["python3", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=2)"]
CMD ["camcal", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
