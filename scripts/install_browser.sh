#!/usr/bin/env bash
# The report's browser test renders report.html in Debian's headless chromium. This installs it
# when it is missing and we are root with apt-get (a fresh CI machine); otherwise one line says
# what to install. Another process (a boot-time apt run, unattended-upgrades) may hold the
# package manager's lock: apt waits for it, and a failed attempt is retried, so a transient lock
# is never a failure.
set -u
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
  exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "make test needs a headless chromium for the report test: install it (Debian: sudo apt-get install chromium)" >&2
  exit 1
fi
echo "installing Debian's chromium for the report test" >&2
wait_lock=(-o DPkg::Lock::Timeout=600)
for attempt in 1 2 3 4 5; do
  if apt-get "${wait_lock[@]}" update -qq &&
     DEBIAN_FRONTEND=noninteractive apt-get "${wait_lock[@]}" install -y -qq chromium >/dev/null; then
    exit 0
  fi
  echo "apt-get failed (attempt $attempt of 5); retrying in $((attempt * 20)) s" >&2
  sleep $((attempt * 20))
done
echo "could not install chromium with apt-get (its messages are above): install it (apt-get install chromium), then run make test again" >&2
exit 1
