#!/usr/bin/env bash
# Install the Debian packages of one group of requirements/debian.txt at their pinned versions.
#   scripts/debian-packages.sh install GROUP   install what is missing (as root, on Debian)
#   scripts/debian-packages.sh refresh         rewrite the pins with the archive's candidates
set -euo pipefail
cd "$(dirname "$0")/.."
LIST=requirements/debian.txt

rows() { grep -v '^\s*#' "$LIST" | awk -v g="$1" 'NF == 3 && (g == "" || $1 == g)'; }

install() {
    local group=$1 missing=() pinned=() current=()
    while read -r _ pkg ver; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
            missing+=("$pkg=$ver")
    done < <(rows "$group")
    if [ ${#missing[@]} -eq 0 ]; then
        echo "Debian packages (${group}): all present"
        return 0
    fi
    if [ "$(id -u)" != "0" ] || ! command -v apt-get >/dev/null 2>&1; then
        echo "not root on Debian: install these Debian packages yourself: ${missing[*]}" >&2
        return 0
    fi
    echo "installing Debian packages (${group}): ${missing[*]}"
    apt-get update -q >/dev/null
    for spec in "${missing[@]}"; do
        if apt-cache madison "${spec%%=*}" | awk '{print $3}' | grep -qxF "${spec#*=}"; then
            pinned+=("$spec")
        else
            echo "pinned ${spec} is no longer in the archive: installing its current version" \
                 "(make lock refreshes $LIST)"
            current+=("${spec%%=*}")
        fi
    done
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
        "${pinned[@]}" "${current[@]}" >/dev/null
}

refresh() {
    apt-get update -q >/dev/null
    local tmp
    tmp=$(mktemp "$LIST.XXXXXX")
    grep '^\s*#' "$LIST" > "$tmp"
    while read -r group pkg _; do
        ver=$(apt-cache policy "$pkg" | awk '/Candidate:/ {print $2}')
        printf '%-9s %-14s %s\n' "$group" "$pkg" "$ver" >> "$tmp"
    done < <(rows "")
    mv "$tmp" "$LIST"
}

case "${1:-}" in
    install) install "${2:?group}" ;;
    refresh) refresh ;;
    *) echo "usage: $0 install GROUP | refresh" >&2; exit 2 ;;
esac
