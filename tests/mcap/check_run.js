#!/usr/bin/env node
// Reads a recorder run's run.mcap with independent readers from npm (package.json here; deploy/run
// installs them into build/npm) and checks it against the run's log.csv:
//
//   @mcap/core                     McapIndexedReader over the file (footer, summary offsets,
//                                  summary, chunk indexes, message indexes) and McapStreamReader
//                                  over the whole file with every CRC checked
//   @foxglove/omgidl-parser        parses each recorded schema (encoding omgidl)
//   @foxglove/omgidl-serialization MessageReader decodes every message with its recorded schema
//
// Checks: the five channels (topic, cdr, schema pgpc::<Type>, omgidl), statistics equal what was
// read, a message index entry per message, the time-base metadata; per sample topic one message
// per log.csv row with the same sample numbers; every DriveCommand's torques (the torque_count
// first values of its fixed array) equal log.csv's tau_* to the last bit; publish_time = the
// message's stamp_ns. Prints the figures and exits 0, or names the first failed check and exits 1.
//
//   node tests/mcap/check_run.js --modules build/npm/node_modules RUN_DIR

'use strict';
const fs = require('fs');
const path = require('path');

function usage() {
  console.error('usage: check_run.js --modules NODE_MODULES_DIR RUN_DIR');
  process.exit(2);
}

const args = process.argv.slice(2);
let modules = null;
let runDir = null;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--modules') modules = args[++i];
  else if (!runDir) runDir = args[i];
  else usage();
}
if (!modules || !runDir) usage();

function load(name) {
  const dir = path.join(path.resolve(modules), name);
  const version = JSON.parse(fs.readFileSync(path.join(dir, 'package.json'), 'utf8')).version;
  return { module: require(dir), version };
}

let failures = 0;
function check(condition, what) {
  if (!condition) {
    console.error(`FAIL: ${what}`);
    ++failures;
  }
  return condition;
}

const EXPECTED = {
  'pgpc/reference': 'pgpc::ReferenceWindow',
  'pgpc/drive_state': 'pgpc::DriveState',
  'pgpc/generalized_force': 'pgpc::GeneralizedForce',
  'pgpc/drive_command': 'pgpc::DriveCommand',
  'pgpc/status': 'pgpc::ComponentStatus',
};
const SAMPLE_TOPICS = ['pgpc/reference', 'pgpc/drive_state', 'pgpc/generalized_force',
                       'pgpc/drive_command'];

/// log.csv: the header's columns and the rows as arrays of strings.
function readLog(file) {
  const lines = fs.readFileSync(file, 'utf8').split('\n').filter((l) => l.length > 0);
  const header = lines[0].split(',');
  return { header, rows: lines.slice(1).map((l) => l.split(',')) };
}

/// The 64 bits of a double, as a BigInt: equal bits, not equal values (-0 != 0, NaN == NaN).
function bits(x) {
  const view = new DataView(new ArrayBuffer(8));
  view.setFloat64(0, x, true);
  return view.getBigUint64(0, true);
}

async function main() {
  const core = load('@mcap/core');
  const parser = load('@foxglove/omgidl-parser');
  const serialization = load('@foxglove/omgidl-serialization');
  console.log(`readers: @mcap/core ${core.version}, @foxglove/omgidl-parser ${parser.version}, ` +
              `@foxglove/omgidl-serialization ${serialization.version}, node ${process.version}`);
  const { McapIndexedReader, McapStreamReader } = core.module;
  const { parseIDL } = parser.module;
  const { MessageReader } = serialization.module;

  const file = path.join(runDir, 'run.mcap');
  check(!fs.existsSync(file + '.part'), 'run.mcap.part is left beside run.mcap');
  const fd = fs.openSync(file, 'r');
  const size = fs.fstatSync(fd).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buffer = Buffer.alloc(Number(length));
      const n = fs.readSync(fd, buffer, 0, Number(length), Number(offset));
      if (n !== Number(length)) throw new Error(`short read at ${offset}`);
      return buffer;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable });

  // Channels and schemas, each schema parsed and a MessageReader made of it.
  const decoders = new Map();   // channel id -> MessageReader
  const topicOf = new Map();    // channel id -> topic
  check(reader.channelsById.size === 5, `5 channels, found ${reader.channelsById.size}`);
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (!check(schema !== undefined, `channel ${channel.topic} has schema ${channel.schemaId}`)) continue;
    check(EXPECTED[channel.topic] === schema.name,
          `channel ${channel.topic}: schema ${schema.name}, expected ${EXPECTED[channel.topic]}`);
    check(channel.messageEncoding === 'cdr', `${channel.topic}: message encoding cdr`);
    check(schema.encoding === 'omgidl', `${schema.name}: schema encoding omgidl`);
    const text = new TextDecoder().decode(schema.data);
    const definitions = parseIDL(text);
    check(definitions.some((d) => d.name === schema.name),
          `${schema.name}: the parsed schema defines it`);
    decoders.set(channel.id, new MessageReader(schema.name, definitions));
    topicOf.set(channel.id, channel.topic);
  }
  for (const topic of Object.keys(EXPECTED)) {
    check([...topicOf.values()].includes(topic), `a channel for ${topic}`);
  }

  // Metadata: the time base.
  let timeBase = null;
  for await (const m of reader.readMetadata({ name: 'pgpc' })) timeBase = m.metadata;
  check(timeBase !== null && timeBase.get('clock') === 'CLOCK_MONOTONIC' &&
        timeBase.get('time_unit') === 'ns', 'metadata "pgpc" gives clock CLOCK_MONOTONIC, ns');

  // Every message through the indexes, each decoded.
  const counts = new Map();
  const samples = new Map();   // topic -> sample numbers, in order
  const commands = new Map();  // sample -> torque of the first DriveCommand of it
  let stampMismatches = 0;
  for await (const message of reader.readMessages()) {
    const topic = topicOf.get(message.channelId);
    counts.set(topic, (counts.get(topic) || 0) + 1);
    const decoded = decoders.get(message.channelId).readMessage(message.data);
    const stamp = BigInt(decoded.stamp_ns);
    if (message.publishTime !== (stamp < 0n ? 0n : stamp)) ++stampMismatches;
    if (SAMPLE_TOPICS.includes(topic)) {
      if (!samples.has(topic)) samples.set(topic, []);
      samples.get(topic).push(BigInt(decoded.sample));
    }
    if (topic === 'pgpc/drive_command' && !commands.has(BigInt(decoded.sample))) {
      // A plain type (idl/topic_bounds.idl): a fixed array and the count of its used values.
      commands.set(BigInt(decoded.sample),
                   Array.from(decoded.torque).slice(0, Number(decoded.torque_count)));
    }
    if (topic === 'pgpc/status') {
      check(typeof decoded.name === 'string' && decoded.name.length > 0,
            'a status message decodes with its component name');
    }
  }
  check(stampMismatches === 0, `publish_time = stamp_ns (${stampMismatches} differ)`);

  // Statistics and indexes agree with what was read.
  const stats = reader.statistics;
  let total = 0;
  for (const n of counts.values()) total += n;
  check(stats !== undefined && stats.messageCount === BigInt(total),
        `statistics.messageCount ${stats && stats.messageCount} = messages read ${total}`);
  for (const [id, topic] of topicOf) {
    check(stats.channelMessageCounts.get(id) === BigInt(counts.get(topic) || 0),
          `statistics count of ${topic}`);
  }
  check(reader.chunkIndexes.length > 0 && stats.chunkCount === reader.chunkIndexes.length,
        `chunk indexes ${reader.chunkIndexes.length} = statistics.chunkCount ${stats.chunkCount}`);
  check((counts.get('pgpc/status') || 0) > 0, 'status messages recorded');

  // The whole file as a stream, every CRC (data section, chunks, summary) validated.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(fs.readFileSync(file));
  let streamed = 0;
  for (let record; (record = stream.nextRecord()) !== undefined;) {
    if (record.type === 'Message') ++streamed;
  }
  check(stream.done(), 'the stream reader reached the footer and the closing magic');
  check(streamed === total, `streamed messages ${streamed} = indexed ${total}`);

  // Against log.csv: one message per row on each sample topic, the same sample numbers.
  const log = readLog(path.join(runDir, 'log.csv'));
  const ks = log.rows.map((r) => BigInt(r[0]));
  for (const topic of SAMPLE_TOPICS) {
    const got = samples.get(topic) || [];
    check(got.length === ks.length, `${topic}: ${got.length} messages for ${ks.length} rows`);
    const sorted = [...got].sort((a, b) => (a < b ? -1 : a > b ? 1 : 0));
    check(sorted.every((k, i) => k === ks[i]), `${topic}: the sample numbers of log.csv`);
  }
  // Every DriveCommand's torques: tau_* of its row, bit for bit.
  const tau = log.header.map((c, i) => (c.startsWith('tau_') ? i : -1)).filter((i) => i >= 0);
  check(tau.length > 0, 'log.csv has tau_ columns');
  let compared = 0;
  let differing = 0;
  let example = null;
  for (const row of log.rows) {
    const torque = commands.get(BigInt(row[0]));
    if (!check(torque !== undefined, `a DriveCommand for row k=${row[0]}`)) continue;
    if (!check(torque.length === tau.length, `k=${row[0]}: ${torque.length} torques`)) continue;
    tau.forEach((column, i) => {
      ++compared;
      if (bits(torque[i]) !== bits(Number(row[column]))) ++differing;
    });
    if (example === null && row[0] === String(Math.floor(log.rows.length / 2))) {
      example = `k=${row[0]} torque ${torque.map((t) => t.toPrecision(17)).join(' ')}`;
    }
  }
  check(differing === 0, `torques differing from log.csv in their bits: ${differing}`);

  console.log(`file: ${size} bytes, ${stats.chunkCount} chunks, ${total} messages`);
  for (const topic of Object.keys(EXPECTED)) console.log(`  ${topic}: ${counts.get(topic) || 0}`);
  console.log(`log.csv: ${log.rows.length} rows; torques compared bit for bit: ${compared}, ` +
              `differing: ${differing}`);
  if (example) console.log(`  e.g. ${example}`);
  fs.closeSync(fd);
  if (failures > 0) {
    console.error(`${failures} check(s) failed`);
    process.exit(1);
  }
  console.log('OK');
}

main().catch((e) => {
  console.error(`FAIL: ${e.stack || e}`);
  process.exit(1);
});
