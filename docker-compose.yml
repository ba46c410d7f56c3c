# A lab's FullCar server: `docker compose up -d`, then open http://SERVER:5006/app
# Put the secrets in a .env file next to this one (never in the repository):
#   FULLCAR_HOST=fullcar.lab.example:5006
#   FULLCAR_BASIC_AUTH=a-long-password
#   FULLCAR_COOKIE_SECRET=a-long-random-string
services:
  fullcar:
    build: .
    image: fullcar:latest
    restart: unless-stopped
    ports:
      - "${FULLCAR_PUBLISH_PORT:-5006}:5006"
    environment:
      FULLCAR_ALLOW_WEBSOCKET_ORIGIN: "${FULLCAR_HOST:-localhost:5006}"
      FULLCAR_NUM_PROCS: "${FULLCAR_NUM_PROCS:-1}"
      FULLCAR_BASIC_AUTH: "${FULLCAR_BASIC_AUTH:-}"
      FULLCAR_COOKIE_SECRET: "${FULLCAR_COOKIE_SECRET:-}"
    volumes:
      - fullcar-data:/data
volumes:
  fullcar-data:
