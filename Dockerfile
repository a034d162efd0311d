# camcal: the app server. WeasyPrint needs Pango, and is only fast with HarfBuzz's
# subset library (libharfbuzz-subset0): ~40 ms a certificate page with it, ~300 ms without.
FROM python:3.11-slim-bookworm

RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        libpango-1.0-0 libpangoft2-1.0-0 libharfbuzz-subset0 fonts-dejavu-core \
        postgresql-client \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /srv/camcal
COPY pyproject.toml README.md alembic.ini ./
COPY app ./app
COPY migrations ./migrations
COPY templates ./templates
COPY static ./static
RUN pip install --no-cache-dir . \
    && useradd --system --home /srv/camcal camcal
USER camcal

ENV CAMCAL_DATABASE_URL=sqlite:////srv/camcal/data/camcal.db
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=3s --retries=5 \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=2)"
CMD ["camcal", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
