#!/usr/bin/env bash
# Set up kcf on a fresh machine: Debian packages (Java for HermiT and the OWL API), a virtualenv in .venv,
# and kcf with its extras. Safe to run again: it only installs what is missing.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

apt_packages=()
command -v java >/dev/null 2>&1 || apt_packages+=(default-jre-headless)
command -v javac >/dev/null 2>&1 || apt_packages+=(default-jdk-headless)
dpkg -s libowlapi-java >/dev/null 2>&1 || apt_packages+=(libowlapi-java)
# headless Chromium and its WebDriver: the browser tests of kcf serve's pages (tests/knowledge/test_browser.py)
dpkg -s chromium >/dev/null 2>&1 || apt_packages+=(chromium)
dpkg -s chromium-driver >/dev/null 2>&1 || apt_packages+=(chromium-driver)
if [ ${#apt_packages[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${apt_packages[*]}"
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${apt_packages[@]}"
fi

[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[dev,pettingzoo,ray,serve,oxigraph,docs,web]"
echo "setup: done (.venv/bin/kcf --version: $(.venv/bin/kcf --version))"
