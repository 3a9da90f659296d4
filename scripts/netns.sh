#!/usr/bin/env bash
# Two network namespaces joined by a veth pair: two "machines" on one host,
# for cli/tests/netns_run.rs (and for trying remote runs by hand). Needs root and
# iproute2.
#
#   scripts/netns.sh up      # granhop-a (10.77.0.1) <-> granhop-b (10.77.0.2)
#   scripts/netns.sh down
#   export GRANHOP_NETNS=granhop-a,granhop-b,10.77.0.1,gh-veth-a   # what the test reads
set -euo pipefail
A=granhop-a
B=granhop-b
case "${1:-}" in
up)
  "$0" down 2>/dev/null || true
  ip netns add "$A"
  ip netns add "$B"
  ip link add gh-veth-a type veth peer name gh-veth-b
  ip link set gh-veth-a netns "$A"
  ip link set gh-veth-b netns "$B"
  ip -n "$A" addr add 10.77.0.1/24 dev gh-veth-a
  ip -n "$B" addr add 10.77.0.2/24 dev gh-veth-b
  for ns in "$A" "$B"; do ip -n "$ns" link set lo up; done
  ip -n "$A" link set gh-veth-a up
  ip -n "$B" link set gh-veth-b up
  echo "$A,$B,10.77.0.1,gh-veth-a"
  ;;
down)
  # Deleting a namespace deletes its end of the veth pair, and with it the pair.
  ip netns del "$A" 2>/dev/null || true
  ip netns del "$B" 2>/dev/null || true
  ;;
*)
  echo "usage: $0 up|down" >&2
  exit 2
  ;;
esac
