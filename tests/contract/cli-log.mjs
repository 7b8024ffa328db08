#!/usr/bin/env node
// cli-log: a contract-check log (JSON Lines) made of real documents of
// `potholed compute`, framed as the daemon would answer them, until the
// daemon can be recorded itself.
//
//   node tests/contract/cli-log.mjs [BINARY] > /tmp/cli.jsonl
//   node tools/contract-check.mjs openapi.yaml /tmp/cli.jsonl
//
// - every examples/*.json: a 200 of POST /coefficients (the document plus
//   "cache": "miss", which only the daemon adds), and its modal members as
//   the 201 of POST /vehicles (with Location) and the 200 of GET
//   /vehicles/{id} (the codec encodes both with the same function), and
//   its CSV table (`compute --format csv`) as the text/csv 200;
// - bad requests: the problem document potholed prints on stderr, as the
//   POST /coefficients response of its status.
// Run from the project root; BINARY defaults to build/potholed.

import { spawnSync } from 'node:child_process';
import { readdirSync, readFileSync } from 'node:fs';

const bin = process.argv[2] ?? 'build/potholed';
const MODAL = ['vehicle_id', 'dofs', 'contacts', 'contact_positions', 'modes', 'lemma_residual',
  'statically_determinate', 'static_contact_forces'];

function compute(input, args = []) {
  const r = spawnSync(bin, ['compute', ...args, '-'], { input, encoding: 'utf8', maxBuffer: 1 << 28 });
  if (r.error) throw r.error;
  if (r.status === 0) return { status: 200, doc: JSON.parse(r.stdout) };
  const doc = JSON.parse(r.stderr);
  return { status: doc.status, doc };
}

function emit(method, path, status, contentType, body, headers = {}) {
  const h = { ...headers };
  if (contentType) h['content-type'] = contentType;
  process.stdout.write(`${JSON.stringify({ method, path, status, content_type: contentType, body, headers: h })}\n`);
}

for (const f of readdirSync('examples').filter((n) => n.endsWith('.json')).sort()) {
  const { status, doc } = compute(readFileSync(`examples/${f}`, 'utf8'));
  if (status !== 200) throw new Error(`examples/${f}: status ${status}: ${JSON.stringify(doc)}`);
  emit('POST', '/coefficients', 200, 'application/json', { ...doc, cache: 'miss' }, { vary: 'Accept' });
  // The same request as Accept: text/csv would have it.
  const csv = spawnSync(bin, ['compute', '--format', 'csv', `examples/${f}`], { encoding: 'utf8', maxBuffer: 1 << 28 });
  if (csv.status !== 0) throw new Error(`examples/${f} --format csv: ${csv.stderr}`);
  emit('POST', '/coefficients', 200, 'text/csv; charset=utf-8; header=present', csv.stdout, { vary: 'Accept' });
  const vehicle = Object.fromEntries(MODAL.filter((k) => k in doc).map((k) => [k, doc[k]]));
  const location = `/vehicles/${doc.vehicle_id}`;
  emit('POST', '/vehicles', 201, 'application/json', vehicle, { location });
  emit('GET', location, 200, 'application/json', vehicle);
}

const qc = { model: 'quarter_car', sprung_mass: 36000, unsprung_mass: 4000, suspension_stiffness: 8e6, tire_stiffness: 2.4e7 };
const cosine = { shape: 'cosine', depth: 0.01, width: 1 };
const mat = (mass, extra = {}) => ({ model: 'matrices', mass, free_stiffness: [[1, -1], [-1, 1]], sensor: [[0, 1]],
  contact_stiffness: [[10]], contact_positions: [0], ...extra });
const bad = [
  ['{"vehicle":', []],                                                             // 400 malformed-json
  ['{"a":1,"a":2}', []],                                                           // 400 duplicate key
  [JSON.stringify({ vehicle: qc, irregularity: cosine, speed: 10 }), ['--max-body-bytes', '16']], // 413
  ['3', []],                                                                       // 422 not an object
  [JSON.stringify({ vehicle: qc, irregularity: cosine, speed: 10, sped: 1 }), []], // 422 unknown member
  [JSON.stringify({ vehicle: qc, irregularity: cosine, speed: 0 }), []],           // 422 out of range
  [JSON.stringify({ vehicle: mat([[1, 1], [2, 1]]), irregularity: cosine, speed: 10 }), []],  // not-symmetric
  [JSON.stringify({ vehicle: mat([[1, 0], [0, -1]]), irregularity: cosine, speed: 10 }), []], // mass not SPD
  [JSON.stringify({ vehicle: mat([[1, 0], [0, 1]], { free_stiffness: [[1, 0], [0, 1], [0, 0]] }),
    irregularity: cosine, speed: 10 }), []],                                       // dimension-mismatch
  [JSON.stringify({ vehicle: { model: 'rigid_body', mass: 1000, pitch_inertia: 100, axles: [
    { position: 0, unsprung_mass: 10, suspension_stiffness: 1e5, tire_stiffness: 1e6 }] },
  irregularity: cosine, speed: 10 }), []],                                         // stiffness not SPD
  [JSON.stringify({ vehicle: qc, irregularity: cosine, speed: 10,
    curves: { speed: { min: 1, max: 2, points: 1000000 } } }), []],                // limit-exceeded
];
for (const [input, args] of bad) {
  const { status, doc } = compute(input, args);
  if (status === 200) throw new Error(`accepted: ${input}`);
  emit('POST', '/coefficients', status, 'application/problem+json', doc);
}
