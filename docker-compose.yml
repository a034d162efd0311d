# camcal on PostgreSQL: the database with a healthcheck, a prestart that waits for it and
# migrates, and the app (two workers) with its own healthcheck. docs/deployment.md tells
# the rest: the reverse proxy, backups, upgrades.
#   CAMCAL_DB_PASSWORD=... docker compose up -d
#   docker compose run --rm app camcal create-user you@your-lab.example --role admin
x-camcal-environment: &camcal-environment
  CAMCAL_DATABASE_URL: postgresql+psycopg://camcal:${CAMCAL_DB_PASSWORD:?set CAMCAL_DB_PASSWORD}@db:5432/camcal
  CAMCAL_PUBLIC_BASE_URL: ${CAMCAL_PUBLIC_BASE_URL:-}
  CAMCAL_LAB_NAME: ${CAMCAL_LAB_NAME:-}
  CAMCAL_LAB_ADDRESS: ${CAMCAL_LAB_ADDRESS:-}
  CAMCAL_LAB_COUNTRY: ${CAMCAL_LAB_COUNTRY:-ZZ}
  CAMCAL_SECURE_COOKIES: ${CAMCAL_SECURE_COOKIES:-false}
  CAMCAL_TRUSTED_PROXIES: ${CAMCAL_TRUSTED_PROXIES:-}
  CAMCAL_KEY_DIR: /var/lib/camcal/keys

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: camcal
      POSTGRES_PASSWORD: ${CAMCAL_DB_PASSWORD:?set CAMCAL_DB_PASSWORD}
      POSTGRES_DB: camcal
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U camcal -d camcal"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  prestart:
    build: .
    image: camcal:latest
    # The healthcheck says the server accepts connections; this waits for it anyway (a
    # first start initialises the database and restarts it once), then migrates.
    command:
      - sh
      - -c
      - |
        for attempt in $$(seq 1 60); do
          pg_isready --quiet -h db -U camcal -d camcal && break
          sleep 1
        done
        exec camcal migrate
    environment: *camcal-environment
    volumes:
      - camcal-data:/var/lib/camcal
    depends_on:
      db:
        condition: service_healthy
    restart: "no"

  app:
    build: .
    image: camcal:latest
    # serve migrates too, which is a no-op at the head the prestart reached.
    command: ["camcal", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
    environment: *camcal-environment
    volumes:
      - camcal-data:/var/lib/camcal
    ports:
      - "127.0.0.1:8000:8000"
    healthcheck:
      test: ["CMD", "python3", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=2)"]
      interval: 10s
      timeout: 3s
      start_period: 20s
      retries: 5
    depends_on:
      prestart:
        condition: service_completed_successfully
    restart: unless-stopped

volumes:
  pgdata:
  camcal-data:
