# PostgreSQL, a one-shot migration, and the app with two workers.
#   docker compose up -d
#   docker compose run --rm app camcal create-user you@lab.example --role admin
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: camcal
      POSTGRES_PASSWORD: ${CAMCAL_DB_PASSWORD:-change-me}
      POSTGRES_DB: camcal
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U camcal -d camcal"]
      interval: 5s
      timeout: 3s
      retries: 10

  migrate:
    build: .
    command: ["camcal", "migrate"]
    environment: &app-env
      CAMCAL_DATABASE_URL: postgresql+psycopg://camcal:${CAMCAL_DB_PASSWORD:-change-me}@db:5432/camcal
      CAMCAL_PUBLIC_BASE_URL: ${CAMCAL_PUBLIC_BASE_URL:-http://localhost:8000}
      CAMCAL_LAB_NAME: ${CAMCAL_LAB_NAME:-camcal calibration laboratory}
    depends_on:
      db:
        condition: service_healthy
    restart: "no"

  app:
    build: .
    # migrate already ran; serve migrates again, which is a no-op at head.
    command: ["camcal", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
    environment: *app-env
    ports:
      - "8000:8000"
    depends_on:
      migrate:
        condition: service_completed_successfully
    restart: unless-stopped

volumes:
  pgdata:
