# A lab's FullCar server: `docker compose up -d`, then open http://SERVER:5006/app
# Put the secrets in a .env file next to this one (never in the repository, mode 0600);
# compose refuses to start without them:
#   FULLCAR_BASIC_AUTH=a-long-password
#   FULLCAR_COOKIE_SECRET=at-least-32-random-bytes   (python -c 'import secrets; print(secrets.token_urlsafe(32))')
# It publishes on 127.0.0.1 only (put a TLS reverse proxy in front); to listen on every
# interface, set FULLCAR_BIND=0.0.0.0 and FULLCAR_HOST=fullcar.lab.example:5006.
services:
  fullcar:
    build: .
    image: fullcar:latest
    restart: unless-stopped
    ports:
      - "${FULLCAR_BIND:-127.0.0.1}:${FULLCAR_PUBLISH_PORT:-5006}:5006"
    environment:
      FULLCAR_ALLOW_WEBSOCKET_ORIGIN: "${FULLCAR_HOST:-localhost:5006}"
      FULLCAR_NUM_PROCS: "${FULLCAR_NUM_PROCS:-1}"
      # The TLS proxy's address as the container sees it (its X-Forwarded-For is believed):
      # each client then has its own login limit, and cookies are Secure.
      FULLCAR_TRUSTED_PROXY: "${FULLCAR_TRUSTED_PROXY:-}"
      FULLCAR_BASIC_AUTH: "${FULLCAR_BASIC_AUTH:?set FULLCAR_BASIC_AUTH (the login password) in .env}"
      FULLCAR_COOKIE_SECRET: "${FULLCAR_COOKIE_SECRET:?set FULLCAR_COOKIE_SECRET (32+ random bytes) in .env}"
    volumes:
      - fullcar-data:/data        # the only writable place besides /tmp
    # A lab's server holds against a careless or hostile user: bounded memory (the server's
    # upload budget, FULLCAR_UPLOAD_BUDGET_MB, 1 GiB by default, fits inside it), a
    # read-only root filesystem, no Linux capabilities, no privilege gained by exec.
    mem_limit: "${FULLCAR_MEM_LIMIT:-3g}"
    read_only: true
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt:
      - no-new-privileges:true
volumes:
  fullcar-data:
