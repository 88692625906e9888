// A Foxglove WebSocket client for the tests, on Foxglove's own client (@foxglove/ws-protocol)
// and the `ws` package: it connects to URL, subscribes to every advertised channel whose
// topic starts with one of PREFIXES, and prints what it receives as JSON lines on stdout
// until the server closes the connection or LIMIT_S seconds pass.
//
//   node client.mjs URL LIMIT_S PREFIX... [--stall-after N] [--leave-after N]
//
// --stall-after N: after N messages, stop reading the socket (a client that hangs);
// --leave-after N: after N messages, close the connection (a client that leaves).
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const args = process.argv.slice(2);
const option = (name) => {
  const i = args.indexOf(name);
  if (i < 0) return undefined;
  const value = Number(args[i + 1]);
  args.splice(i, 2);
  return value;
};
const stallAfter = option("--stall-after");
const leaveAfter = option("--leave-after");
const [url, limitS, ...prefixes] = args;
const out = (obj) =>
  process.stdout.write(JSON.stringify(obj, (_k, v) => (typeof v === "bigint" ? v.toString() : v)) + "\n");

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const topics = new Map();
const decoder = new TextDecoder();
let received = 0;

client.on("open", () => out({ type: "open", protocol: ws.protocol }));
client.on("serverInfo", (info) => out({ type: "serverInfo", info }));
client.on("status", (status) => out({ type: "status", status }));
client.on("error", (error) => out({ type: "error", error: String(error) }));
client.on("advertise", (channels) => {
  out({
    type: "advertise",
    channels: channels.map((c) => ({ id: c.id, topic: c.topic, schemaName: c.schemaName, encoding: c.encoding, schemaEncoding: c.schemaEncoding, schemaBytes: c.schema.length })),
  });
  for (const c of channels) {
    if (prefixes.some((p) => c.topic.startsWith(p))) {
      topics.set(client.subscribe(c.id), c.topic);
    }
  }
});
client.on("time", (t) => out({ type: "time", timestamp: t.timestamp }));
client.on("message", (m) => {
  received += 1;
  const text = decoder.decode(new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength));
  out({ type: "message", topic: topics.get(m.subscriptionId), timestamp: m.timestamp, data: JSON.parse(text) });
  if (stallAfter !== undefined && received === stallAfter) {
    out({ type: "stalled" });
    ws._socket.pause();
  }
  if (leaveAfter !== undefined && received === leaveAfter) {
    out({ type: "left" });
    client.close();
  }
});
client.on("close", (event) => {
  out({ type: "close", code: event.code ?? null });
  process.exit(0);
});
setTimeout(() => {
  out({ type: "timeout" });
  process.exit(0);
}, Number(limitS) * 1000);
