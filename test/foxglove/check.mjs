// One-off check of slide_sim recordings with Foxglove's own TypeScript libraries.
import { McapStreamReader } from '@mcap/core';
import { parse } from '@foxglove/rosmsg';
import { MessageReader, MessageWriter } from '@foxglove/rosmsg2-serialization';
import fs from 'fs';
const reader = new McapStreamReader();
reader.append(fs.readFileSync(process.argv[2]));
const schemas = new Map(), channels = new Map(), codecs = new Map();
let n = 0, bad = 0; const counts = {};
for (let rec; (rec = reader.nextRecord()); ) {
  if (rec.type === 'Schema') schemas.set(rec.id, rec);
  else if (rec.type === 'Channel') channels.set(rec.id, rec);
  else if (rec.type === 'Message') {
    const ch = channels.get(rec.channelId);
    let codec = codecs.get(ch.id);
    if (!codec) {
      const s = schemas.get(ch.schemaId);
      const defs = parse(new TextDecoder().decode(s.data), { ros2: true });
      codec = [new MessageReader(defs), new MessageWriter(defs)];
      codecs.set(ch.id, codec);
    }
    const msg = codec[0].readMessage(rec.data);
    const again = codec[1].writeMessage(msg);
    if (Buffer.compare(Buffer.from(again), Buffer.from(rec.data)) !== 0) {
      bad++; if (bad < 4) console.log('differs', ch.topic, again.length, rec.data.length);
    }
    n++; counts[ch.topic] = (counts[ch.topic] || 0) + 1;
  }
}
console.log(JSON.stringify({ messages: n, differ: bad, counts }));
