#!/usr/bin/env bash
# Credentials and Zenoh configs for a secured remote run (docs/REMOTE.md):
# a CA, a TLS certificate for the bridge's address, a user/password
# dictionary with a random password per identity, and one JSON5 config per
# process. The bridge's config carries the access control: only `controller`
# may publish motor commands (and plan requests), only `planner` plans;
# everyone authenticated may subscribe. Needs openssl.
#
#   scripts/remote_credentials.sh <out-dir> <bridge-ip>
set -euo pipefail
out=${1:?usage: $0 <out-dir> <bridge-ip>}
ip=${2:?usage: $0 <out-dir> <bridge-ip>}
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "$out exists and is not empty: refusing to overwrite credentials" >&2
  exit 2
fi
# Everything is made in a folder of its own and moved into place at the end:
# a failure leaves no half-made credentials behind.
mkdir -p "$out"
final=$(cd "$out" && pwd)
work=$(mktemp -d "$final.partial.XXXXXX")
trap 'rm -rf "$work"' EXIT
out=$final
cd "$work"

openssl req -x509 -newkey rsa:2048 -nodes -days 365 -subj "/CN=granhop-ca" \
  -keyout ca.key -out ca.pem 2>/dev/null
openssl req -newkey rsa:2048 -nodes -subj "/CN=granhop-bridge" \
  -keyout bridge.key -out bridge.csr 2>/dev/null
printf 'subjectAltName=IP:%s\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n' \
  "$ip" > bridge.ext
openssl x509 -req -in bridge.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 365 \
  -extfile bridge.ext -out bridge.pem 2>/dev/null
rm -f bridge.csr bridge.ext ca.srl
chmod 600 ca.key bridge.key

: > users.txt
for who in controller planner viewer; do
  password=$(openssl rand -hex 16)
  echo "$who:$password" >> users.txt
  cat > "$who.json5" <<JSON
{
  mode: "client",
  connect: { endpoints: ["tls/$ip:7447"] },
  scouting: { multicast: { enabled: false } },
  transport: {
    link: { tls: { root_ca_certificate: "$out/ca.pem" } },
    auth: { usrpwd: { user: "$who", password: "$password" } },
  },
}
JSON
  chmod 600 "$who.json5"
done
chmod 600 users.txt

cat > bridge.json5 <<JSON
{
  mode: "peer",
  listen: { endpoints: ["tls/$ip:7447"] },
  scouting: { multicast: { enabled: false }, gossip: { enabled: false } },
  transport: {
    link: {
      tls: { listen_certificate: "$out/bridge.pem", listen_private_key: "$out/bridge.key" },
    },
    auth: { usrpwd: { dictionary_file: "$out/users.txt" } },
  },
  access_control: {
    enabled: true,
    default_permission: "deny",
    rules: [
      {
        id: "declarations",
        permission: "allow",
        flows: ["ingress", "egress"],
        messages: ["declare_subscriber", "declare_queryable", "query", "reply",
                   "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"],
        key_exprs: ["**"],
      },
      { id: "data_out", permission: "allow", flows: ["egress"], messages: ["put"], key_exprs: ["**"] },
      { id: "commands_in", permission: "allow", flows: ["ingress"], messages: ["put"],
        key_exprs: ["granhop/*/command", "granhop/*/plan_request"] },
      { id: "plans_in", permission: "allow", flows: ["ingress"], messages: ["put"],
        key_exprs: ["granhop/*/plan"] },
    ],
    subjects: [
      { id: "everyone" },
      { id: "controller", usernames: ["controller"] },
      { id: "planner", usernames: ["planner"] },
    ],
    policies: [
      { rules: ["declarations", "data_out"], subjects: ["everyone"] },
      { rules: ["commands_in"], subjects: ["controller"] },
      { rules: ["plans_in"], subjects: ["planner"] },
    ],
  },
}
JSON
chmod 600 bridge.json5
cd /
rmdir "$final"
mv "$work" "$final"
trap - EXIT
echo "wrote $out/{ca.pem,bridge.pem,bridge.key,users.txt,bridge.json5,controller.json5,planner.json5,viewer.json5}"
