// A Foxglove WebSocket client (@foxglove/ws-protocol, the protocol library
// Foxglove itself uses) for granhop's live-view test.
//
// Usage: node client.mjs URL TIMEOUT_S
//
// Connects to URL (retrying until the server is up), subscribes to /state
// and /frames once they are advertised, and waits for one message of each.
// Prints one JSON line: {"channels": [advertised topics], "state": first
// state as JSON, "state_encoding": ..., "frame_schema": ..., "frame_bytes": n}.
// Exits 0 once both arrived, 1 on timeout.
import protocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = protocol;

// The Foxglove SDK's server speaks the protocol under its current name,
// foxglove.sdk.v1 (ws-protocol's foxglove.websocket.v1, renamed); Foxglove
// offers both, and so does this client.
const SUBPROTOCOLS = ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL];

const [url, timeoutS] = [process.argv[2], Number(process.argv[3] ?? 60)];
const wanted = ["/state", "/frames"];
const result = { channels: [] };
const bySubscription = new Map();

function finish(code) {
  console.log(JSON.stringify(result));
  process.exit(code);
}

setTimeout(() => {
  result.error = "timed out";
  finish(1);
}, timeoutS * 1000);

function connect() {
  const client = new FoxgloveClient({
    ws: new WebSocket(url, SUBPROTOCOLS),
  });
  let opened = false;
  client.on("open", () => {
    opened = true;
  });
  // Not up yet: try again shortly.
  client.on("error", () => {});
  client.on("close", () => {
    if (!opened) {
      setTimeout(connect, 100);
    }
  });
  client.on("advertise", (channels) => {
    for (const channel of channels) {
      result.channels.push(channel.topic);
      if (wanted.includes(channel.topic)) {
        bySubscription.set(client.subscribe(channel.id), channel);
      }
    }
  });
  client.on("message", ({ subscriptionId, data }) => {
    const channel = bySubscription.get(subscriptionId);
    if (channel?.topic === "/state" && result.state === undefined) {
      result.state = JSON.parse(new TextDecoder().decode(data));
      result.state_encoding = channel.encoding;
    }
    if (channel?.topic === "/frames" && result.frame_bytes === undefined) {
      result.frame_bytes = data.byteLength;
      result.frame_schema = channel.schemaName;
    }
    if (result.state !== undefined && result.frame_bytes !== undefined) {
      client.close();
      finish(0);
    }
  });
}

connect();
