#!/usr/bin/env bash
# The five real Blender environments the add-on's tests run in.
#
#   debian  Debian bookworm's `blender` package (3.4.1, embedded Python 3.11)
#   bpy42   the official Blender-as-a-module wheel from PyPI, 4.2 LTS (bpy==4.2.23, CPython 3.11)
#   bpy45   the same, 4.5 LTS (bpy==4.5.17, CPython 3.11)
#   bpy     the same, 5.0 (bpy==5.0.1, CPython 3.11)
#           each bpy* in a virtual environment of its own (they want numpy<2)
#   sid     Blender from Debian unstable (5.2 LTS, Python 3.14) in a debootstrap chroot
#
# Usage:
#   .ci/blender_envs.sh setup [ENV...]               build what is missing (all five by default)
#   .ci/blender_envs.sh run ENV -- ARGS...          run Blender of ENV with ARGS, status passed through
#       debian: blender -b --factory-startup --python-exit-code 1 ARGS
#       bpy, bpy42, bpy45: <venv>/bin/python ARGS  (a script that imports bpy)
#       sid:    the chroot's blender -b --factory-startup --python-exit-code 1 ARGS,
#               with the repo (and /tmp) bind-mounted at the same paths
#   .ci/blender_envs.sh shell-sid -- CMD...          run any command inside the sid chroot
#   .ci/blender_envs.sh versions                     one line per env: name, Blender, Python
#   .ci/blender_envs.sh check ENV...                 exit 0 if each ENV is set up, else 2
#   .ci/blender_envs.sh path ENV                     print the env's directory (bpy* venv, sid chroot)
#
# Everything heavy lives under ${SHOAL_CACHE:-/var/cache/shoal}: bpy-venv/, bpy42-venv/,
# bpy45-venv/, wheels/ (pip downloads shared by the three venvs, ~370 MB for each bpy),
# sid-chroot/, debootstrap-cache/ and sid-apt-archives/ (.debs), logs/. Each setup step
# leaves a marker file and is skipped when the marker says it is done; a half-finished
# chroot or venv (no marker) is removed and rebuilt.
#
# The sid chroot's mounts (proc, dev, sys, the repo, /tmp) are made in a private mount
# namespace (unshare --mount) that exists only as long as the command: they vanish when it
# ends, however it ends, and are never visible outside, so concurrent runs do not disturb
# each other and nothing stays mounted inside the cache.
#
# Environment: SHOAL_CACHE, SHOAL_BPY_VERSION (5.0.1), SHOAL_BPY42_VERSION (4.2.23),
# SHOAL_BPY45_VERSION (4.5.17), SHOAL_SID_MIRROR
# (http://deb.debian.org/debian), SHOAL_SID_BINDS (extra colon-separated host paths to
# bind-mount into the chroot at the same path).
# Exit status 2: usage error or an environment that is not set up.
set -euo pipefail

SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_DIR=$(cd "$SCRIPT_DIR/.." && pwd)
CACHE=${SHOAL_CACHE:-/var/cache/shoal}
CHROOT=$CACHE/sid-chroot
# The bpy-module environments: the venv and the bpy release of each. PyPI keeps only the
# releases of the LTS lines still supported (4.2, 4.5) and the latest ones, all cp311 up to 5.0.
declare -A BPY_VENV=([bpy]=$CACHE/bpy-venv [bpy42]=$CACHE/bpy42-venv [bpy45]=$CACHE/bpy45-venv)
declare -A BPY_VERSION=([bpy]=${SHOAL_BPY_VERSION:-5.0.1} [bpy42]=${SHOAL_BPY42_VERSION:-4.2.23}
                        [bpy45]=${SHOAL_BPY45_VERSION:-4.5.17})
SID_MIRROR=${SHOAL_SID_MIRROR:-http://deb.debian.org/debian}
# python3-requests: Blender's bundled extensions add-on (bl_pkg) imports it at every start and
# prints a traceback without it; the blender package only recommends it. A chroot set up before
# gets it at the next `setup sid` (the package step runs again when this list changes).
SID_PACKAGES=(blender python3-dev python3-numpy python3-pytest python3-matplotlib python3-cattr python3-requests
              pybind11-dev python3-pybind11 cmake g++ make libglm-dev ninja-build)
APT_NOVALID=(-o Acquire::Check-Valid-Until=false)
# Oldest Blender first (the order of setup, `versions` and the test runs).
ENVS=(debian bpy42 bpy45 bpy sid)
DEBOOTSTRAP_MARK=$CHROOT/.shoal-debootstrap-done
PACKAGES_MARK=$CHROOT/.shoal-packages-done
SYS_PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin

export DEBIAN_FRONTEND=noninteractive

log() { printf '[blender_envs] %s\n' "$*" >&2; }
die() { printf '[blender_envs] error: %s\n' "$1" >&2; exit "${2:-1}"; }
run_v() { log "+ $*"; "$@"; }

# Run "$@" with its output in a log file; on failure show the end of the log.
run_logged() {
    local logfile=$1; shift
    mkdir -p "$(dirname "$logfile")"
    log "+ $* (output: $logfile)"
    if ! "$@" >"$logfile" 2>&1; then
        log "failed; last lines of $logfile:"
        tail -n 60 "$logfile" >&2
        return 1
    fi
}

# Hold an exclusive lock on $CACHE/.NAME.lock until the calling (sub)shell ends.
take_lock() {
    mkdir -p "$CACHE"
    exec {LOCK_FD}>"$CACHE/.$1.lock"
    if ! flock -n "$LOCK_FD"; then
        log "waiting for another setup of '$1' to finish"
        flock "$LOCK_FD"
    fi
}

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# ---------------------------------------------------------------------------------------
# host packages
apt_lists_present() { compgen -G '/var/lib/apt/lists/*Packages*' >/dev/null; }

apt_install_host() {  # apt-get update only when needed: no lists, or the install failed
    if ! apt_lists_present; then
        run_v apt-get update -q
    fi
    if ! run_v apt-get install -y -q --no-install-recommends "$@"; then
        log "install failed; refreshing package lists and trying again"
        run_v apt-get update -q
        run_v apt-get install -y -q --no-install-recommends "$@"
    fi
}

# ---------------------------------------------------------------------------------------
# debian: bookworm's blender
setup_debian() {
    local t0; t0=$(now)
    # Blender, and what the add-on and its tests import inside it: Debian's blender package
    # does not pull in numpy.
    local want=(blender python3-numpy python3-pytest python3-matplotlib) missing=() p
    for p in "${want[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
    done
    if [[ ${#missing[@]} -eq 0 ]]; then
        log "debian: blender, numpy, pytest and matplotlib already installed, skipping"
    else
        log "debian: installing ${missing[*]}"
        # With their recommended packages, as a user would install them.
        if ! apt_lists_present; then run_v apt-get update -q; fi
        if ! run_v apt-get install -y -q "${missing[@]}"; then
            run_v apt-get update -q
            run_v apt-get install -y -q "${missing[@]}"
        fi
    fi
    log "debian: done in $(elapsed "$t0") s"
}

# ---------------------------------------------------------------------------------------
# bpy: the PyPI module in its own venv
find_python311() {
    local py
    for py in python3.11 python3 /usr/bin/python3.11; do
        if command -v "$py" >/dev/null 2>&1 &&
           "$py" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
            "$py" -c 'import sys; print(sys.executable)'; return 0
        fi
    done
    return 1
}

# What the venv of bpy env $1 gets, in BPY_REQS.
bpy_reqs() { BPY_REQS=("bpy==${BPY_VERSION[$1]}" "numpy<2" "pytest" "matplotlib"); }

venv_ok() {  # $1: a bpy env
    local venv=${BPY_VENV[$1]} BPY_REQS; bpy_reqs "$1"
    [[ -f $venv/.shoal-ready && -x $venv/bin/python ]] &&
        [[ $(cat "$venv/.shoal-ready") == "${BPY_REQS[*]}" ]] &&
        "$venv/bin/python" -c 'import sys' 2>/dev/null
}

setup_bpy_env() {  # $1: bpy, bpy42 or bpy45
    local env=$1 t0 py; t0=$(now)
    local venv=${BPY_VENV[$env]} BPY_REQS; bpy_reqs "$env"
    local mark=$venv/.shoal-ready
    take_lock "$env-venv"
    if venv_ok "$env"; then
        log "$env: venv $venv ready (${BPY_REQS[*]}), skipping"
    else
        if ! py=$(find_python311); then
            log "$env: no CPython 3.11 with venv found; installing Debian's python3.11-venv"
            apt_install_host python3.11-venv
            py=$(find_python311) || die "$env: still no usable python3.11"
        fi
        log "$env: using $py ($("$py" -c 'import sys; print(sys.version.split()[0])'))"
        if [[ -e $venv && ! -f $mark ]] || { [[ -x $venv/bin/python ]] && ! "$venv/bin/python" -c 'import sys' 2>/dev/null; }; then
            log "$env: removing unfinished or broken venv $venv"
            rm -rf --one-file-system "$venv"
        fi
        rm -f "$mark"
        [[ -x $venv/bin/python ]] || run_v "$py" -m venv "$venv"
        # The wheels (bpy's is ~370 MB) are kept in $CACHE/wheels: install from there, and
        # download into it only what is missing.
        local pip=("$venv/bin/python" -m pip --disable-pip-version-check)
        mkdir -p "$CACHE/wheels"
        log "+ ${pip[*]} install --no-index --find-links $CACHE/wheels ${BPY_REQS[*]}"
        if ! "${pip[@]}" install --no-index --find-links "$CACHE/wheels" "${BPY_REQS[@]}" \
                >"$CACHE/logs/$env-pip-install-cached.log" 2>&1; then
            log "$env: wheels not all cached yet; downloading them into $CACHE/wheels"
            run_logged "$CACHE/logs/$env-pip-download.log" \
                "${pip[@]}" download --progress-bar off -d "$CACHE/wheels" "${BPY_REQS[@]}"
            run_logged "$CACHE/logs/$env-pip-install.log" \
                "${pip[@]}" install --no-index --find-links "$CACHE/wheels" "${BPY_REQS[@]}"
        fi
        printf '%s\n' "${BPY_REQS[*]}" >"$mark"
    fi
    log "$env: done in $(elapsed "$t0") s"
}

setup_bpy() { setup_bpy_env bpy; }
setup_bpy42() { setup_bpy_env bpy42; }
setup_bpy45() { setup_bpy_env bpy45; }

# ---------------------------------------------------------------------------------------
# sid: Debian unstable in a chroot

# Fail if anything is mounted at or below $1 in this mount namespace.
assert_nothing_mounted_under() {
    local dir=$1 m
    m=$(findmnt -rn -o TARGET | awk -v d="$dir" '$0 == d || index($0, d "/") == 1') || true
    if [[ -n $m ]]; then
        log "mounted under $dir:"; printf '  %s\n' $m >&2
        die "refusing to touch $dir while something is mounted there"
    fi
}

# In a private mount namespace: mount proc/dev/sys and the binds chosen by $1 into the
# chroot, then chroot and run "$@" in directory $2 (or / where that is not in the chroot).
#   $1 = sys: nothing more
#        repo: the repo, /tmp and $SHOAL_SID_BINDS, each at its own path
#        apt: $CACHE/sid-apt-archives as the chroot's /var/cache/apt/archives (setup)
# Binds are pairs SRC DST (DST the path inside the chroot).
sid_exec() {
    local what=$1 cwd=$2; shift 2
    local binds=() b
    case $what in
        sys) ;;
        repo)
            binds=(/tmp /tmp "$REPO_DIR" "$REPO_DIR")
            if [[ -n ${SHOAL_SID_BINDS:-} ]]; then
                local IFS=: extra; extra=($SHOAL_SID_BINDS); unset IFS
                for b in "${extra[@]}"; do [[ -n $b ]] && binds+=("$b" "$b"); done
            fi ;;
        apt)
            mkdir -p "$CACHE/sid-apt-archives/partial"
            binds=("$CACHE/sid-apt-archives" /var/cache/apt/archives) ;;
        *) die "sid_exec: bad bind set '$what'" ;;
    esac
    # The environment goes through, minus what belongs to the host's Pythons and toolchains.
    env -u PYTHONHOME -u PYTHONPATH -u PYTHONSTARTUP -u VIRTUAL_ENV -u PYENV_VERSION \
        -u PYENV_ROOT -u PYENV_DIR -u LD_LIBRARY_PATH -u LD_PRELOAD -u CONDA_PREFIX \
        PATH="$SYS_PATH" HOME=/root \
        unshare --mount --propagation private -- bash -euo pipefail -c '
        root=$1 nbinds=$2; shift 2
        binds=("${@:1:nbinds}"); shift "$nbinds"
        cwd=$1; shift
        mount -t proc proc "$root/proc"
        mount --rbind /dev "$root/dev" 2>/dev/null || echo "[blender_envs] warning: /dev not bound" >&2
        mount --rbind /sys "$root/sys" 2>/dev/null || echo "[blender_envs] warning: /sys not bound" >&2
        for ((i = 0; i < ${#binds[@]}; i += 2)); do
            src=${binds[i]} dst=${binds[i+1]}
            [[ -e $src ]] || continue
            src=$(readlink -f "$src")
            [[ $dst == "${binds[i]}" ]] && dst=$src
            [[ $root$dst -ef $src ]] && continue    # already visible through an earlier bind
            if [[ -d $src ]]; then mkdir -p "$root$dst"
            else mkdir -p "$(dirname "$root$dst")"; [[ -e $root$dst ]] || touch "$root$dst"; fi
            mount --rbind "$src" "$root$dst"
        done
        exec chroot "$root" /bin/sh -c '\''cd "$1" 2>/dev/null || cd /; shift; exec "$@"'\'' sh "$cwd" "$@"
    ' sid_exec "$CHROOT" "${#binds[@]}" "${binds[@]}" "$cwd" "$@"
}

chroot_ready() { [[ -f $DEBOOTSTRAP_MARK && -f $PACKAGES_MARK && -x $CHROOT/usr/bin/blender ]]; }

setup_sid() {
    local t0 t1; t0=$(now)
    take_lock sid-chroot
    if ! command -v debootstrap >/dev/null 2>&1; then
        log "sid: installing debootstrap"
        apt_install_host debootstrap
    fi

    # (1) debootstrap
    t1=$(now)
    if [[ -f $DEBOOTSTRAP_MARK && -x $CHROOT/usr/bin/apt-get ]]; then
        log "sid: debootstrap of $CHROOT already done, skipping"
    else
        if [[ -e $CHROOT ]]; then
            log "sid: $CHROOT exists without a finished debootstrap: removing it to start again"
            assert_nothing_mounted_under "$CHROOT"
            rm -rf --one-file-system "$CHROOT"
        fi
        mkdir -p "$CACHE/debootstrap-cache"
        # In a private mount namespace so nothing debootstrap mounts can be left behind.
        run_logged "$CACHE/logs/sid-debootstrap.log" \
            unshare --mount --propagation private -- \
            debootstrap --variant=minbase --cache-dir="$CACHE/debootstrap-cache" \
            sid "$CHROOT" "$SID_MIRROR"
        # Faster, smaller package installs; no services started; stale Release files accepted.
        mkdir -p "$CHROOT/etc/dpkg/dpkg.cfg.d" "$CHROOT/etc/apt/apt.conf.d"
        cat >"$CHROOT/etc/dpkg/dpkg.cfg.d/90shoal" <<'EOF'
force-unsafe-io
path-exclude=/usr/share/doc/*
path-include=/usr/share/doc/*/copyright
path-exclude=/usr/share/man/*
path-exclude=/usr/share/info/*
EOF
        cat >"$CHROOT/etc/apt/apt.conf.d/90shoal" <<'EOF'
Acquire::Check-Valid-Until "false";
APT::Install-Recommends "false";
Acquire::Languages "none";
EOF
        printf '#!/bin/sh\nexit 101\n' >"$CHROOT/usr/sbin/policy-rc.d"
        chmod +x "$CHROOT/usr/sbin/policy-rc.d"
        [[ -s $CHROOT/etc/resolv.conf ]] || cp -L /etc/resolv.conf "$CHROOT/etc/resolv.conf"
        date -u +%FT%TZ >"$DEBOOTSTRAP_MARK"
        rm -f "$PACKAGES_MARK"
    fi
    log "sid: debootstrap step took $(elapsed "$t1") s"

    # (2) packages inside
    t1=$(now)
    if [[ -f $PACKAGES_MARK && $(cat "$PACKAGES_MARK") == "${SID_PACKAGES[*]}" && -x $CHROOT/usr/bin/blender ]]; then
        log "sid: packages already installed in the chroot, skipping"
    else
        rm -f "$PACKAGES_MARK"
        # An install cut short last time leaves packages unpacked but not configured.
        sid_exec sys / dpkg --configure -a
        run_logged "$CACHE/logs/sid-apt-update.log" \
            sid_exec apt / apt-get "${APT_NOVALID[@]}" update
        run_logged "$CACHE/logs/sid-apt-install.log" \
            sid_exec apt / apt-get "${APT_NOVALID[@]}" install -y --no-install-recommends "${SID_PACKAGES[@]}"
        printf '%s\n' "${SID_PACKAGES[*]}" >"$PACKAGES_MARK"
    fi
    log "sid: package step took $(elapsed "$t1") s"
    log "sid: done in $(elapsed "$t0") s"
}

# ---------------------------------------------------------------------------------------
# running

env_available() {
    case $1 in
        debian) command -v blender >/dev/null 2>&1 ;;
        bpy|bpy42|bpy45) venv_ok "$1" ;;
        sid) chroot_ready ;;
        *) return 1 ;;
    esac
}

require_env() {
    case $1 in debian|bpy|bpy42|bpy45|sid) ;; *) die "unknown environment '$1' (one of: ${ENVS[*]})" 2 ;; esac
    env_available "$1" || die "environment '$1' is not set up: run '$0 setup $1' first" 2
}

run_env() {
    local env=$1; shift
    require_env "$env"
    case $env in
        # Debian's Blender takes its Python from the first python3.11 on PATH: started from a
        # pyenv or venv it would lose the system's numpy. Give it the system's PATH.
        debian) exec env -u PYTHONHOME -u PYTHONPATH -u VIRTUAL_ENV -u PYENV_VERSION -u PYENV_DIR \
                    PATH="$SYS_PATH" blender -b --factory-startup --python-exit-code 1 "$@" ;;
        bpy|bpy42|bpy45) exec "${BPY_VENV[$env]}/bin/python" "$@" ;;
        sid) sid_exec repo "$PWD" blender -b --factory-startup --python-exit-code 1 "$@" ;;
    esac
}

VERSION_PY='import sys, bpy; print("SHOAL_ENV_VERSION", bpy.app.version_string, sys.version.split()[0], flush=True)'

env_versions() {  # prints "BLENDER_VERSION PYTHON_VERSION" of $1
    local out
    case $1 in
        debian) out=$(env -u PYTHONHOME -u PYTHONPATH PATH="$SYS_PATH" blender -b --factory-startup --python-exit-code 1 --python-expr "$VERSION_PY" 2>&1) ;;
        bpy|bpy42|bpy45) out=$("${BPY_VENV[$1]}/bin/python" -c "$VERSION_PY" 2>&1) ;;
        sid) out=$(sid_exec sys / blender -b --factory-startup --python-exit-code 1 --python-expr "$VERSION_PY" 2>&1) ;;
    esac || true
    out=$(grep '^SHOAL_ENV_VERSION ' <<<"$out" | head -n1 | cut -d' ' -f2-) || true
    [[ -n $out ]] || return 1
    echo "$out"
}

print_versions() {  # of the environments given, or of all
    local env v status=0 envs=("$@")
    [[ ${#envs[@]} -gt 0 ]] || envs=("${ENVS[@]}")
    for env in "${envs[@]}"; do
        if ! env_available "$env"; then
            printf '%-7s %-24s %s\n' "$env" "not set up" "-"; status=1; continue
        fi
        if v=$(env_versions "$env"); then
            # version_string may hold spaces ("3.4.1" vs "5.2.2 LTS"): the Python version is last
            printf '%-7s Blender %-16s Python %s\n' "$env" "${v% *}" "${v##* }"
        else
            printf '%-7s %-24s %s\n' "$env" "FAILED to start" "-"; status=1
        fi
    done
    return $status
}

# ---------------------------------------------------------------------------------------
cmd_setup() {
    local targets=("$@") t t0 status=0
    [[ ${#targets[@]} -gt 0 ]] || targets=("${ENVS[@]}")
    [[ $(id -u) == 0 ]] || die "setup needs root (apt-get, debootstrap, chroot)"
    mkdir -p "$CACHE/logs"
    t0=$(now)
    for t in "${targets[@]}"; do
        case $t in
            # Each in a process of its own: inside `f || ...` bash ignores set -e, so a failed
            # step would go on and write its "done" marker.
            debian|bpy|bpy42|bpy45|sid) bash "${BASH_SOURCE[0]}" _setup-one "$t" || { log "$t: setup FAILED"; status=1; } ;;
            *) die "unknown environment '$t' (one of: ${ENVS[*]})" 2 ;;
        esac
    done
    log "setup finished in $(elapsed "$t0") s"
    # The environments just set up: one not asked for and not there is no failure of this setup.
    print_versions "${targets[@]}" || status=1
    return $status
}

main() {
    local cmd=${1:-}; shift || true
    case $cmd in
        setup) cmd_setup "$@" ;;
        _setup-one) "setup_$1" ;;
        run)
            [[ $# -ge 1 ]] || die "usage: $0 run ENV -- ARGS..." 2
            local env=$1; shift
            [[ ${1:-} == -- ]] && shift
            run_env "$env" "$@" ;;
        shell-sid)
            [[ ${1:-} == -- ]] && shift
            [[ $# -ge 1 ]] || die "usage: $0 shell-sid -- CMD..." 2
            require_env sid
            sid_exec repo "$PWD" "$@" ;;
        versions) print_versions ;;
        check)
            [[ $# -ge 1 ]] || die "usage: $0 check ENV..." 2
            local e; for e in "$@"; do require_env "$e"; done ;;
        path)
            case ${1:-} in
                bpy|bpy42|bpy45) echo "${BPY_VENV[$1]}" ;; sid) echo "$CHROOT" ;; debian) command -v blender ;;
                *) die "usage: $0 path ENV" 2 ;;
            esac ;;
        -h|--help|help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' ;;
        *) die "usage: $0 {setup [ENV...]|run ENV -- ARGS...|shell-sid -- CMD...|versions|check ENV...|path ENV}" 2 ;;
    esac
}

main "$@"
