#!/usr/bin/env bash
# The Debian packages two checks of the test suite need, installed with apt-get where they are
# missing: chromium (the Rerun web viewer screenshot, tests/screenshot/) and slurm-wlm (the
# Slurm recipe test, tests/slurm/run.sh; its install also makes the munge user and
# /etc/munge/munge.key). This is the only part of the suite that changes the machine, so it is
# a step of its own: tests/run.sh installs nothing outside the checkout, and says SKIP, with
# the reason, for a check whose package is missing.
#
# Needs root and apt-get; without them, or when apt-get fails, it says what it could not
# install and exits 0, so that the suite still runs everything else.
set -uo pipefail

missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
for tool in munged slurmctld slurmd sbatch; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    missing+=(slurm-wlm)
    break
  fi
done
if [ "${#missing[@]}" = 0 ]; then
  exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "tests/system-packages.sh: not installing ${missing[*]} (needs root and apt-get);" \
    "the checks that need them will say SKIP" >&2
  exit 0
fi
echo "tests/system-packages.sh: installing ${missing[*]} with apt-get" >&2
log=$(mktemp /tmp/mountsim-apt.XXXXXX)
if ! (apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq --no-install-recommends "${missing[@]}") >"$log" 2>&1; then
  tail -n 5 "$log" >&2
  echo "tests/system-packages.sh: apt-get could not install ${missing[*]};" \
    "the checks that need them will say SKIP" >&2
fi
rm -f "$log"
exit 0
