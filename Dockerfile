# FullCar dashboard for a lab's own server.
#   docker build -t fullcar .
#   docker run -p 127.0.0.1:5006:5006 -v fullcar-data:/data --env-file .env fullcar
# Settings (environment): FULLCAR_ALLOW_WEBSOCKET_ORIGIN (comma-separated host[:port] the
# browsers use), FULLCAR_NUM_PROCS, FULLCAR_BASIC_AUTH (a password, or a JSON file of
# user: password), FULLCAR_COOKIE_SECRET (signs the login cookie), FULLCAR_TRUSTED_PROXY.
# Without FULLCAR_BASIC_AUTH the server makes a password for the run and prints it once (it
# binds 0.0.0.0 in here); FULLCAR_ALLOW_NO_LOGIN=1 serves without one. The documentation is
# served at /docs. See docs/deployment.md.

# -- build: resolve and install the pinned dependencies into a virtual environment --------
FROM python:3.12-slim AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 NUMBA_CACHE_DIR=/opt/numba-cache
WORKDIR /src
COPY constraints.txt pyproject.toml README.md ./
COPY fullcar ./fullcar
RUN python -m venv /opt/venv \
 && /opt/venv/bin/pip install --upgrade pip \
 && /opt/venv/bin/pip install -c constraints.txt . \
 && /opt/venv/bin/pip uninstall -y pip \
 && cd / && /opt/venv/bin/python -m fullcar.compiling
# The solver's numba kernels compiled once here (about 100 s of one core, as the first start's
# child process compiles them: fullcar.compiling.COMPILE_OPT), not at the first start; from /
# so the installed package is imported (numba keys its cache by the source's path).

# -- docs: the documentation built once (a lab's server is offline), served at /docs -------
# Its own venv, so Sphinx and matplotlib stay out of the image that runs the server.
FROM python:3.12-slim AS docs
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1 NUMBA_CACHE_DIR=/tmp/numba-cache \
    MPLBACKEND=Agg
WORKDIR /src
COPY constraints.txt pyproject.toml README.md ./
COPY fullcar ./fullcar
COPY app ./app
COPY static ./static
COPY docs ./docs
RUN python -m venv /opt/docsenv \
 && /opt/docsenv/bin/pip install -c constraints.txt '.[docs]' \
 && /opt/docsenv/bin/python -m sphinx -q -b html docs /opt/docs-html

# -- run: the venv, the dashboard and its static files; no compilers, no pip -------------
FROM python:3.12-slim
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin fullcar \
 && mkdir -p /data \
 && chown fullcar:fullcar /data
COPY --from=build /opt/venv /opt/venv
COPY --from=build --chown=fullcar:fullcar /opt/numba-cache /opt/numba-cache
COPY app /srv/fullcar/app
COPY static /srv/fullcar/static
COPY --from=docs /opt/docs-html /srv/fullcar/docs
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    NUMBA_CACHE_DIR=/opt/numba-cache \
    FULLCAR_APP_DIR=/srv/fullcar/app \
    FULLCAR_DATA_DIR=/data \
    FULLCAR_ADDRESS=0.0.0.0 \
    FULLCAR_PORT=5006 \
    FULLCAR_NUM_PROCS=1 \
    FULLCAR_ALLOW_WEBSOCKET_ORIGIN=localhost:5006,127.0.0.1:5006 \
    FULLCAR_GENERATE_LOGIN=1 \
    FULLCAR_DOCS_DIR=/srv/fullcar/docs
VOLUME ["/data"]
WORKDIR /srv/fullcar
USER fullcar
EXPOSE 5006
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD ["python", "-c", "import sys, urllib.request; sys.exit(0 if urllib.request.urlopen('http://127.0.0.1:5006/liveness', timeout=4).status == 200 else 1)"]
CMD ["fullcar", "serve"]
