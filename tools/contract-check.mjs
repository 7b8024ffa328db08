#!/usr/bin/env node
// contract-check: validates recorded HTTP responses against an OpenAPI 3.1
// document.
//
//   node tools/contract-check.mjs [--coverage] [--require-coverage]
//                                 [--allow-missing LIST] SPEC LOGFILE
//
// LOGFILE is JSON Lines, one object per response:
//   {"method": "POST", "path": "/coefficients", "status": 200,
//    "content_type": "application/json", "body": <parsed JSON or a string>,
//    "headers": {"lower-case-name": "value", ...}}
//
// For each line: the operation is found by path (templated segments such as
// {id} match one non-empty segment; literal segments win) and method; the
// response by status (exact, then 1XX..5XX, then default); the content type
// must be one the response lists (same type/subtype, and every parameter the
// spec names present with the same value); a text/csv body must be RFC 4180
// (CRLF records, each as wide as the header); a JSON body is validated with Ajv
// (JSON Schema 2020-12, as OpenAPI 3.1 uses); an application/x-ndjson body is
// checked line by line (below); every required response header must be
// present and match its schema.  An undocumented path, method or
// status is a failure.  Three conventions of the daemon are honoured:
//   - a method a known path does not answer, with status 405, is checked
//     against the 405 response its other operations document;
//   - HEAD on a path with a GET (and no head operation) is checked against
//     the GET's responses, without a body;
//   - a path under no `paths` entry is checked against the root extension
//     `x-unknown-path-responses` (a Responses object), when present.
//
// An application/x-ndjson body (a batch's answer) is one JSON document a
// line, each ending in "\n": every line must parse, be an object whose
// member `line` is an integer >= 1 greater than the line before's, and, when
// the media type object has the extension `x-ndjson-line-schema` (a Schema
// object), the rest of the line without `line` must validate against it (the
// daemon inserts `line` into documents whose schemas allow no other
// members).
//
// --coverage lists the documented (path, method, status) triples never seen;
// --require-coverage also exits 2 when one was not seen, except for the
// statuses of --allow-missing (a comma list such as 500,503, or 5XX,default).
//
// Exit status: 0 every response conforms; 1 a response does not (or a log
// line is unusable); 2 coverage required and incomplete; 3 bad usage, or the
// spec or the log cannot be read.

import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { parse as parseYaml } from 'yaml';

const require = createRequire(import.meta.url);
const Ajv2020 = require('ajv/dist/2020').default;
const addFormats = require('ajv-formats').default;

const METHODS = ['get', 'put', 'post', 'delete', 'options', 'head', 'patch', 'trace'];
const SPEC_ID = 'urn:contract-check:spec';
const MAX_ERRORS_PER_RESPONSE = 10;
const UNKNOWN_PATH = '(unknown path)';

function usage(msg) {
  const line =
    'usage: node contract-check.mjs [--coverage] [--require-coverage] ' +
    '[--allow-missing STATUS,...] SPEC LOGFILE\n';
  if (msg === undefined) {
    process.stdout.write(line);
    process.exit(0);
  }
  process.stderr.write(`contract-check: ${msg}\n${line}`);
  process.exit(3);
}

// The spec or the log cannot be used: exit 3 without the usage line.
function die(msg) {
  process.stderr.write(`contract-check: ${msg}\n`);
  process.exit(3);
}

function parseArgs(argv) {
  const opt = { coverage: false, requireCoverage: false, allowMissing: new Set(), files: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--coverage') opt.coverage = true;
    else if (a === '--require-coverage') opt.requireCoverage = opt.coverage = true;
    else if (a === '--allow-missing' || a.startsWith('--allow-missing=')) {
      const v = a.includes('=') ? a.slice(a.indexOf('=') + 1) : argv[++i];
      if (v === undefined || v === '') usage('--allow-missing needs a comma list of statuses');
      for (const s of v.split(',')) {
        const t = s.trim();
        if (!/^([1-5]([0-9]{2}|XX)|default)$/i.test(t)) usage(`--allow-missing: bad status '${t}'`);
        opt.allowMissing.add(t.toUpperCase() === 'DEFAULT' ? 'default' : t.toUpperCase());
      }
    } else if (a === '--help' || a === '-h') usage();
    else if (a.startsWith('--')) usage(`unknown option ${a}`);
    else opt.files.push(a);
  }
  if (opt.files.length !== 2) usage('need SPEC and LOGFILE');
  return opt;
}

// ---- the spec -------------------------------------------------------------

function pointerGet(doc, ref) {
  if (!ref.startsWith('#')) throw new Error(`only local $ref is supported: ${ref}`);
  let v = doc;
  for (const raw of ref.slice(1).split('/').slice(1)) {
    const key = decodeURIComponent(raw).replace(/~1/g, '/').replace(/~0/g, '~');
    if (v === null || typeof v !== 'object' || !(key in v)) throw new Error(`unresolved $ref ${ref}`);
    v = v[key];
  }
  return v;
}

// Follows Reference Objects ({$ref}) outside schemas: responses, headers...
function deref(doc, obj) {
  const seen = new Set();
  while (obj && typeof obj === 'object' && typeof obj.$ref === 'string') {
    if (seen.has(obj.$ref)) throw new Error(`$ref cycle at ${obj.$ref}`);
    seen.add(obj.$ref);
    obj = pointerGet(doc, obj.$ref);
  }
  return obj;
}

// Keywords whose value is a map of names to schemas (or to lists): their keys
// are names, not keywords, and are never stripped or rewritten as such.
const NAME_MAPS = new Set(['properties', 'patternProperties', '$defs', 'definitions', 'dependentSchemas']);

// A copy of a schema that Ajv can compile: local component refs made
// absolute (into the registered spec schema) and x- extensions dropped.
function rewriteSchema(node, isNameMap = false) {
  if (Array.isArray(node)) return node.map((n) => rewriteSchema(n));
  if (node === null || typeof node !== 'object') return node;
  const out = {};
  for (const [k, v] of Object.entries(node)) {
    if (isNameMap) {
      out[k] = rewriteSchema(v);
      continue;
    }
    if (k.startsWith('x-')) continue;
    if (k === '$ref' && typeof v === 'string' && v.startsWith('#/components/schemas/')) {
      out[k] = `${SPEC_ID}#/$defs/${v.slice('#/components/schemas/'.length)}`;
    } else if (k === '$ref' && typeof v === 'string' && v.startsWith('#')) {
      throw new Error(`schema $ref outside components/schemas is not supported: ${v}`);
    } else if (k === 'example' || k === 'examples' || k === 'const' || k === 'enum' || k === 'default') {
      out[k] = v; // data, not schemas
    } else if (k === 'dependentRequired') {
      out[k] = v;
    } else {
      out[k] = rewriteSchema(v, NAME_MAPS.has(k));
    }
  }
  return out;
}

function loadSpec(file) {
  let doc;
  try {
    doc = parseYaml(readFileSync(file, 'utf8'));
  } catch (e) {
    die(`cannot read ${file}: ${e.message}`);
  }
  if (!doc || typeof doc !== 'object' || typeof doc.openapi !== 'string' || !doc.openapi.startsWith('3.1')) {
    die(`${file} is not an OpenAPI 3.1 document`);
  }
  const ajv = new Ajv2020({
    strict: true,
    strictTypes: false,
    strictTuples: false,
    strictRequired: false, // oneOf: [{required: [a]}, {required: [b]}] is an idiom
    allowUnionTypes: true,
    allErrors: true,
    validateFormats: true,
  });
  addFormats(ajv);
  // OpenAPI's own schema keywords: annotations for validation purposes.
  for (const keyword of ['discriminator', 'example', 'xml', 'externalDocs']) ajv.addKeyword({ keyword });
  const defs = {};
  for (const [name, s] of Object.entries(doc.components?.schemas ?? {})) {
    try {
      defs[name] = rewriteSchema(s);
    } catch (e) {
      die(`${file}: components/schemas/${name}: ${e.message}`);
    }
  }
  ajv.addSchema({ $id: SPEC_ID, $defs: defs });
  // Compile every component now, so that a schema Ajv cannot use (an unknown
  // keyword, a bad pattern) is reported as such and not as a failed response.
  for (const name of Object.keys(defs)) {
    try {
      ajv.getSchema(`${SPEC_ID}#/$defs/${name}`);
    } catch (e) {
      die(`${file}: components/schemas/${name}: ${e.message}`);
    }
  }

  let paths;
  try {
    paths = Object.entries(doc.paths ?? {}).map(([template, item]) => ({
      template,
      segments: template.split('/'),
      item: deref(doc, item),
    }));
  } catch (e) {
    die(`${file}: paths: ${e.message}`);
  }
  return { doc, ajv, paths, validators: new Map() };
}

function validatorFor(spec, key, schema) {
  let v = spec.validators.get(key);
  if (!v) {
    v = spec.ajv.compile(rewriteSchema(schema));
    spec.validators.set(key, v);
  }
  return v;
}

function matchPath(spec, path) {
  const segs = path.split('/');
  let best = null;
  let bestLiterals = -1;
  for (const p of spec.paths) {
    if (p.segments.length !== segs.length) continue;
    let literals = 0;
    let ok = true;
    for (let i = 0; i < segs.length && ok; i++) {
      const t = p.segments[i];
      if (/^\{[^}]+\}$/.test(t)) ok = segs[i] !== '';
      else if (t === segs[i]) literals++;
      else ok = false;
    }
    if (ok && literals > bestLiterals) {
      best = p;
      bestLiterals = literals;
    }
  }
  return best;
}

function findResponse(spec, responses, status) {
  if (!responses) return null;
  const s = String(status);
  for (const key of [s, `${s[0]}XX`, `${s[0]}xx`, 'default']) {
    if (key in responses) return { key, response: deref(spec.doc, responses[key]) };
  }
  return null;
}

// ---- media types ----------------------------------------------------------

function parseMediaType(text) {
  const [essence, ...params] = String(text).split(';');
  const [type, subtype] = essence.trim().toLowerCase().split('/');
  const p = {};
  for (const param of params) {
    const eq = param.indexOf('=');
    if (eq < 0) continue;
    const name = param.slice(0, eq).trim().toLowerCase();
    let value = param.slice(eq + 1).trim();
    if (value.startsWith('"') && value.endsWith('"')) value = value.slice(1, -1);
    p[name] = name === 'charset' ? value.toLowerCase() : value;
  }
  return { type, subtype, params: p };
}

// True when the actual content type is covered by the spec's media type key.
function mediaMatches(specKey, actual) {
  const s = parseMediaType(specKey);
  const a = parseMediaType(actual);
  if (!a.type || !a.subtype) return false;
  if (s.type !== '*' && s.type !== a.type) return false;
  if (s.subtype !== '*' && s.subtype !== a.subtype) return false;
  return Object.entries(s.params).every(([k, v]) => a.params[k] === v);
}

function isCsvMedia(text) {
  const { type, subtype } = parseMediaType(text);
  return type === 'text' && subtype === 'csv';
}

// RFC 4180: CRLF-ended records, optionally quoted fields ("" for a quote),
// and, with header=present, every record as wide as the header.  Returns
// the problems found (at most a few).
function csvProblems(text) {
  const problems = [];
  let width = -1;
  let fields = 1;
  let record = 0;
  let quoted = false;
  let atStart = true;
  for (let i = 0; i < text.length && problems.length < 3; i++) {
    const ch = text[i];
    if (quoted) {
      if (ch === '"' && text[i + 1] === '"') i++;
      else if (ch === '"') quoted = false;
      continue;
    }
    if (ch === '"' && atStart) {
      quoted = true;
      atStart = false;
    } else if (ch === ',') {
      fields++;
      atStart = true;
    } else if (ch === '\r' && text[i + 1] === '\n') {
      if (width < 0) width = fields;
      else if (fields !== width) problems.push(`CSV record ${record + 1} has ${fields} fields, the header ${width}`);
      record++;
      fields = 1;
      atStart = true;
      i++;
    } else if (ch === '\r' || ch === '\n') {
      problems.push(`CSV record ${record + 1}: a bare ${ch === '\r' ? 'CR' : 'LF'} (records end in CRLF)`);
    } else if (ch === '"') {
      problems.push(`CSV record ${record + 1}: a quote inside an unquoted field`);
    } else {
      atStart = false;
    }
  }
  if (quoted) problems.push('CSV: a quoted field is not closed');
  else if (text.length > 0 && !text.endsWith('\r\n')) problems.push('CSV: the last record does not end in CRLF');
  if (record === 0 && problems.length === 0) problems.push('CSV: no header record');
  return problems;
}

function isNdjsonMedia(text) {
  const { type, subtype } = parseMediaType(text);
  return type === 'application' && subtype === 'x-ndjson';
}

// The problems of an NDJSON body (see the header), at most a few; validate
// is the line schema's validator, or null.
function ndjsonProblems(text, validate) {
  const problems = [];
  const add = (msg) => {
    if (problems.length < MAX_ERRORS_PER_RESPONSE) problems.push(msg);
  };
  if (text.length > 0 && !text.endsWith('\n')) add('NDJSON: the last line does not end in a newline');
  const lines = text.split('\n');
  if (lines[lines.length - 1] === '') lines.pop();
  let last = 0;
  for (let i = 0; i < lines.length; i++) {
    const where = `NDJSON line ${i + 1}`;
    let doc;
    try {
      doc = JSON.parse(lines[i]);
    } catch (e) {
      add(`${where} is not JSON: ${describe(lines[i])}`);
      continue;
    }
    if (doc === null || typeof doc !== 'object' || Array.isArray(doc)) {
      add(`${where} is not an object: ${describe(doc)}`);
      continue;
    }
    if (Object.keys(doc)[0] !== 'line') add(`${where}: its first member is not "line"`);
    if (!Number.isInteger(doc.line) || doc.line < 1) {
      add(`${where}: "line" is not an integer >= 1: ${describe(doc.line)}`);
    } else {
      if (doc.line <= last) add(`${where}: "line" ${doc.line} does not increase (after ${last})`);
      last = doc.line;
    }
    if (validate) {
      const { line: _line, ...rest } = doc;
      if (!validate(rest)) for (const m of ajvMessages(validate.errors)) add(`${where} (line ${describe(doc.line)}): ${m}`);
    }
  }
  return problems;
}

function isJsonMedia(text) {
  const { type, subtype } = parseMediaType(text);
  return type === 'application' && (subtype === 'json' || subtype.endsWith('+json'));
}

// ---- one response ----------------------------------------------------------

function describe(v) {
  const s = JSON.stringify(v);
  return s === undefined ? String(v) : s.length > 60 ? `${s.slice(0, 57)}...` : s;
}

function ajvMessages(errors) {
  const out = [];
  for (const e of errors ?? []) {
    let msg = `${e.instancePath || '(root)'} ${e.message}`;
    if (e.keyword === 'additionalProperties') msg += `: '${e.params.additionalProperty}'`;
    else if (e.keyword === 'enum') msg += `: ${describe(e.params.allowedValues)}`;
    else if (e.keyword === 'const') msg += `: ${describe(e.params.allowedValue)}`;
    out.push(`${msg} (${e.schemaPath.replace(`${SPEC_ID}#/$defs/`, '#/components/schemas/')})`);
  }
  return out;
}

function headerValue(headers, name) {
  if (!headers || typeof headers !== 'object') return undefined;
  const want = name.toLowerCase();
  for (const [k, v] of Object.entries(headers)) {
    if (k.toLowerCase() === want) return Array.isArray(v) ? v.join(', ') : v;
  }
  return undefined;
}

// Checks one log entry; returns {problems: [...], seen: [[path, METHOD, key]...]}.
function checkEntry(spec, entry) {
  const problems = [];
  const seen = [];
  const method = String(entry.method).toLowerCase();
  const path = String(entry.path).split(/[?#]/)[0];
  const status = entry.status;

  let responses = null;
  let where = null; // [template, METHOD] for coverage
  let bodyless = false;
  const match = matchPath(spec, path);
  if (!match) {
    const unknown = spec.doc['x-unknown-path-responses'];
    if (!unknown) return { problems: [`path not documented`], seen };
    responses = unknown;
    where = [[UNKNOWN_PATH, '*']];
  } else if (METHODS.includes(method) && match.item[method]) {
    responses = match.item[method].responses;
    where = [[match.template, method.toUpperCase()]];
  } else if (method === 'head' && match.item.get) {
    responses = match.item.get.responses;
    bodyless = true;
    where = []; // HEAD borrows GET's responses; it covers nothing itself
  } else if (status === 405) {
    where = [];
    for (const m of METHODS) {
      const op = match.item[m];
      if (op?.responses?.['405']) {
        responses ??= op.responses;
        where.push([match.template, m.toUpperCase()]);
      }
    }
    if (!responses) return { problems: [`method not documented for ${match.template}, and no operation there documents 405`], seen };
  } else {
    return { problems: [`method not documented for ${match.template}`], seen };
  }

  const found = findResponse(spec, responses, status);
  if (!found) return { problems: [`status ${status} not documented`], seen };
  for (const [p, m] of where) seen.push([p, m, found.key]);
  const { key, response } = found;
  const loc = `${where[0]?.[0] ?? match?.template}:${where[0]?.[1] ?? method}:${key}`;

  // Headers (Content-Type is described by `content`, never by `headers`).
  for (const [name, hdrRef] of Object.entries(response.headers ?? {})) {
    if (name.toLowerCase() === 'content-type') continue;
    const hdr = deref(spec.doc, hdrRef);
    const value = headerValue(entry.headers, name);
    if (value === undefined || value === null) {
      if (hdr.required) problems.push(`required header ${name} is missing`);
      continue;
    }
    if (hdr.schema) {
      const v = validatorFor(spec, `${loc}:header:${name}`, hdr.schema);
      if (!v(String(value))) {
        for (const m of ajvMessages(v.errors)) problems.push(`header ${name} ${describe(value)}: ${m}`);
      }
    }
  }

  // Body.
  const content = response.content ?? {};
  const mediaKeys = Object.keys(content);
  const body = entry.body;
  const hasBody = !(body === undefined || body === null || body === '');
  const ct = entry.content_type ?? headerValue(entry.headers, 'content-type');
  if (mediaKeys.length === 0) {
    if (hasBody && !bodyless) problems.push(`the response documents no body, but one was sent: ${describe(body)}`);
    return { problems, seen };
  }
  if (ct === undefined || ct === null || ct === '') {
    if (bodyless && !hasBody) return { problems, seen };
    problems.push(`no content type; expected one of ${mediaKeys.join(', ')}`);
    return { problems, seen };
  }
  const mediaKey = mediaKeys.find((k) => mediaMatches(k, ct));
  if (mediaKey === undefined) {
    problems.push(`content type ${describe(ct)} not documented; expected one of ${mediaKeys.join(', ')}`);
    return { problems, seen };
  }
  if (bodyless) {
    if (hasBody) problems.push('a HEAD response must not carry a body');
    return { problems, seen };
  }
  const media = content[mediaKey];
  let instance = body;
  if (isJsonMedia(mediaKey) && typeof body === 'string') {
    try {
      instance = JSON.parse(body);
    } catch {
      problems.push(`body is not JSON: ${describe(body)}`);
      return { problems, seen };
    }
  }
  if (instance === undefined) {
    problems.push('no body');
    return { problems, seen };
  }
  if (isCsvMedia(mediaKey) && typeof instance === 'string') problems.push(...csvProblems(instance));
  if (isNdjsonMedia(mediaKey)) {
    if (typeof instance !== 'string') {
      problems.push(`an NDJSON body must be recorded as text: ${describe(instance)}`);
    } else {
      const lineSchema = media['x-ndjson-line-schema'];
      const v = lineSchema ? validatorFor(spec, `${loc}:ndjson-line:${mediaKey}`, lineSchema) : null;
      problems.push(...ndjsonProblems(instance, v));
    }
  }
  if (media.schema) {
    const v = validatorFor(spec, `${loc}:body:${mediaKey}`, media.schema);
    if (!v(instance)) {
      const msgs = ajvMessages(v.errors);
      problems.push(...msgs.slice(0, MAX_ERRORS_PER_RESPONSE));
      if (msgs.length > MAX_ERRORS_PER_RESPONSE) problems.push(`... and ${msgs.length - MAX_ERRORS_PER_RESPONSE} more schema errors`);
    }
  }
  // RFC 9457: a problem's status is the response's.
  if (/problem\+json$/i.test(parseMediaType(ct).subtype ?? '') && instance && typeof instance === 'object' &&
      'status' in instance && instance.status !== status) {
    problems.push(`problem document says status ${describe(instance.status)}, the response is ${status}`);
  }
  return { problems, seen };
}

// ---- main ------------------------------------------------------------------

function documentedTriples(spec) {
  const out = [];
  for (const p of spec.paths) {
    for (const m of METHODS) {
      const op = p.item[m];
      if (!op) continue;
      for (const key of Object.keys(op.responses ?? {})) out.push([p.template, m.toUpperCase(), key]);
    }
  }
  for (const key of Object.keys(spec.doc['x-unknown-path-responses'] ?? {})) out.push([UNKNOWN_PATH, '*', key]);
  return out;
}

function main() {
  const opt = parseArgs(process.argv.slice(2));
  const [specFile, logFile] = opt.files;
  const spec = loadSpec(specFile);
  let text;
  try {
    text = readFileSync(logFile, 'utf8');
  } catch (e) {
    die(`cannot read ${logFile}: ${e.message}`);
  }

  let checked = 0;
  let failed = 0;
  const seen = new Set();
  const lines = text.split('\n');
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i].trim();
    if (line === '') continue;
    checked++;
    const n = i + 1;
    let entry;
    try {
      entry = JSON.parse(line);
    } catch (e) {
      failed++;
      console.log(`FAIL ${logFile}:${n}: not a JSON line: ${e.message}`);
      continue;
    }
    if (!entry || typeof entry !== 'object' || typeof entry.method !== 'string' ||
        typeof entry.path !== 'string' || !Number.isInteger(entry.status)) {
      failed++;
      console.log(`FAIL ${logFile}:${n}: a line needs "method" and "path" (strings) and "status" (an integer)`);
      continue;
    }
    const label = `${entry.method.toUpperCase()} ${entry.path} ${entry.status}`;
    let result;
    try {
      result = checkEntry(spec, entry);
    } catch (e) {
      result = { problems: [`cannot check: ${e.message}`], seen: [] };
    }
    for (const t of result.seen) seen.add(t.join(' '));
    if (result.problems.length > 0) {
      failed++;
      for (const p of result.problems) console.log(`FAIL ${logFile}:${n}: ${label}: ${p}`);
    }
  }

  let missingRequired = 0;
  if (opt.coverage) {
    const all = documentedTriples(spec);
    const missing = all.filter((t) => !seen.has(t.join(' ')));
    for (const [p, m, key] of missing) {
      const allowed = opt.allowMissing.has(key) || (/^[1-5]\d\d$/.test(key) && opt.allowMissing.has(`${key[0]}XX`));
      if (!allowed) missingRequired++;
      console.log(`NOT SEEN ${m} ${p} ${key}${allowed ? ' (allowed)' : ''}`);
    }
    console.log(`coverage: ${all.length - missing.length} of ${all.length} documented responses seen` +
      (missing.length > missingRequired ? `, ${missing.length - missingRequired} missing allowed` : ''));
  }
  console.log(`${checked} responses checked, ${failed} failed`);
  if (failed > 0) process.exit(1);
  if (opt.requireCoverage && missingRequired > 0) process.exit(2);
  process.exit(0);
}

main();
