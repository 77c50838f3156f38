# Sourced by .ci/run (as root, with `set -euo pipefail`): start a throw-away PostgreSQL
# cluster on 127.0.0.1 for the batch store tests and export RAILMODAL_TEST_POSTGRES_URL.
# Idempotent (an already running server on the port is reused) and never fails the run:
# without a server the PostgreSQL tests skip.
_railmodal_postgres() {
  local bindir port dir url
  bindir=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1)
  if [ -z "$bindir" ] || [ ! -x "$bindir/initdb" ]; then
    echo "postgres.sh: PostgreSQL is not installed; PostgreSQL tests will skip" >&2
    return 0
  fi
  port=${RAILMODAL_TEST_POSTGRES_PORT:-54329}
  dir=${RAILMODAL_TEST_POSTGRES_DIR:-/tmp/railmodal-ci-postgres}
  if ! "$bindir/pg_isready" -q -h 127.0.0.1 -p "$port"; then
    if [ ! -s "$dir/PG_VERSION" ]; then
      rm -rf "$dir"
      mkdir -p "$dir"
      chown postgres:postgres "$dir"
      chmod 700 "$dir"
      runuser -u postgres -- "$bindir/initdb" -D "$dir" -A trust -U postgres --no-sync \
        >/dev/null || { echo "postgres.sh: initdb failed" >&2; return 0; }
    fi
    # A server killed earlier leaves its pid file behind.
    if ! runuser -u postgres -- "$bindir/pg_ctl" -D "$dir" status >/dev/null 2>&1; then
      rm -f "$dir/postmaster.pid"
    fi
    runuser -u postgres -- "$bindir/pg_ctl" -D "$dir" -l "$dir/server.log" -w -t 60 \
      -o "-h 127.0.0.1 -p $port -k /tmp -c fsync=off -c max_connections=50" start \
      >/dev/null || { echo "postgres.sh: server did not start (see $dir/server.log)" >&2; return 0; }
  fi
  if ! runuser -u postgres -- "$bindir/psql" -h 127.0.0.1 -p "$port" -U postgres -tAc \
      "SELECT 1 FROM pg_database WHERE datname = 'railmodal_test'" 2>/dev/null | grep -q 1; then
    runuser -u postgres -- "$bindir/createdb" -h 127.0.0.1 -p "$port" -U postgres railmodal_test \
      || { echo "postgres.sh: createdb failed" >&2; return 0; }
  fi
  url="postgresql://postgres@127.0.0.1:$port/railmodal_test"
  export RAILMODAL_TEST_POSTGRES_URL="$url"
  echo "postgres.sh: PostgreSQL ready at $url"
}
_railmodal_postgres || true
unset -f _railmodal_postgres
