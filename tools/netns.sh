#!/usr/bin/env bash
# Rehearses a race across hosts on one machine (as root): network namespaces
# joined by veth pairs to a bridge, one "host" for the server and one per
# agent.
#
#   tools/netns.sh up N [PREFIX]     N+1 hosts: PREFIX-h0 (the server), PREFIX-h1..hN
#   tools/netns.sh down [PREFIX]     removes every namespace and link it made
#   tools/netns.sh peers N [PREFIX]  the hosts' addresses, comma-separated
#                                    (PITWALL_DDS_PEERS for unicast discovery)
#   tools/netns.sh exec I [PREFIX] -- COMMAND...   COMMAND on host I
#
# PREFIX (default pwk, at most 8 characters) names everything: the bridge
# lives in a namespace of its own (PREFIX-br, bridge PREFIXbr), each host i
# has one interface PREFIXv with address 198.18.0.(10+i)/24 (198.18.0.0/15
# is set aside for network tests: RFC 2544) and its own loopback. Nothing is
# added to the namespace this script runs in, and no route leads out: the
# hosts reach each other only. Start processes on a host with
# `ip netns exec PREFIX-hI env PITWALL_DDS_INTERFACE=PREFIXv ...`
# (multicast discovery), adding PITWALL_DDS_PEERS=$(tools/netns.sh peers N)
# for unicast discovery; pitwall-race --netns PREFIX does it for a race.
# `up` removes what it made when a step fails; `down` is safe to repeat.
set -euo pipefail

die() { echo "netns.sh: $*" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || die "needs root (ip netns)"

prefix_ok() { [[ "$1" =~ ^[a-z][a-z0-9]{0,7}$ ]] || die "prefix '$1': 1-8 lower-case letters and digits"; }

address() { echo "198.18.0.$((10 + $1))"; }

hosts_of() {  # PREFIX: the existing host namespaces
  ip netns list | awk '{print $1}' | grep -E "^$1-h[0-9]+$" || true
}

down() {
  local p="$1" ns
  for ns in $(hosts_of "$p") "$p-br"; do
    ip netns list | awk '{print $1}' | grep -qx "$ns" && ip netns delete "$ns"
  done
  return 0
}

up() {
  local n="$1" p="$2" i
  [[ "$n" =~ ^[0-9]+$ ]] && ((n >= 1 && n <= 64)) || die "up N: N agents' hosts, 1..64"
  [ -z "$(hosts_of "$p")" ] || die "hosts $p-h* exist already (tools/netns.sh down $p)"
  trap 'echo "netns.sh: up failed; removing what it made" >&2; down "$p"' ERR
  ip netns add "$p-br"
  ip -n "$p-br" link add "${p}br" type bridge
  ip -n "$p-br" link set "${p}br" up
  for ((i = 0; i <= n; ++i)); do
    ip netns add "$p-h$i"
    ip -n "$p-h$i" link set lo up
    ip -n "$p-h$i" link add "${p}v" type veth peer name "${p}p$i" netns "$p-br"
    ip -n "$p-h$i" addr add "$(address "$i")/24" dev "${p}v"
    ip -n "$p-h$i" link set "${p}v" up multicast on
    ip -n "$p-br" link set "${p}p$i" master "${p}br" up
  done
  trap - ERR
  echo "up: $((n + 1)) hosts $p-h0..$p-h$n on bridge ${p}br (interface ${p}v, $(address 0)..$(address "$n"))"
}

peers() {
  local n="$1" i out=""
  for ((i = 0; i <= n; ++i)); do out+="${out:+,}$(address "$i")"; done
  echo "$out"
}

cmd="${1:-}"
shift || true
case "$cmd" in
  up) [ $# -ge 1 ] || die "up N [PREFIX]"; p="${2:-pwk}"; prefix_ok "$p"; up "$1" "$p" ;;
  down) p="${1:-pwk}"; prefix_ok "$p"; down "$p"; echo "down: $p" ;;
  peers) [ $# -ge 1 ] || die "peers N [PREFIX]"; peers "$1" ;;
  exec)
    [ $# -ge 2 ] || die "exec I [PREFIX] -- COMMAND..."
    i="$1"; shift
    p=pwk
    if [ "$1" != "--" ]; then p="$1"; shift; fi
    [ "${1:-}" = "--" ] && shift
    prefix_ok "$p"
    exec ip netns exec "$p-h$i" env PITWALL_DDS_INTERFACE="${p}v" "$@"
    ;;
  *) sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
