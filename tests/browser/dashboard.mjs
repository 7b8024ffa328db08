#!/usr/bin/env node
// The dashboard in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core from tools/package-lock.json), against a live daemon.
//
//   node tests/browser/dashboard.mjs --base http://127.0.0.1:PORT
//        --out DIR --cases load,half_car,... [--report FILE]
//        [--auth-base http://127.0.0.1:PORT2 --token TOKEN]
//
// --auth-base names a second daemon, started with --auth-token-file
// holding TOKEN, for the case "token".
//
// Every case opens a fresh page and fails on a console error, an uncaught
// exception, a failed request, an HTTP error it did not provoke on purpose,
// or any request to another origin.  The numbers on the page are compared
// with the API's own answers, fetched here from the same daemon with the
// request documents the page sent.  The report is one JSON object
// {"cases": [{"name", "status": "pass"|"fail", "detail", "ms"}]}, written
// to --report (and stdout); the exit status is 0 when every case passed.

import { writeFileSync, readdirSync } from 'node:fs';
import { opt, chromium, Failure } from './lib.mjs';

// Every case of every module of cases/, by name; "@module" in --cases
// stands for all the cases of cases/module.mjs, in their order.
const modules = {};
const CASES = {};
for (const f of readdirSync(new URL('./cases/', import.meta.url)).filter((n) => n.endsWith('.mjs')).sort()) {
  const m = await import(new URL(`./cases/${f}`, import.meta.url));
  modules[f.replace(/\.mjs$/, '')] = Object.keys(m.CASES);
  for (const [k, v] of Object.entries(m.CASES)) {
    if (CASES[k]) throw new Error(`case ${k} is in two modules`);
    CASES[k] = v;
  }
}
const wanted = opt.cases.flatMap((c) => (c.startsWith('@') ? modules[c.slice(1)] ?? [`no module ${c}`] : [c]));


const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
});
const report = { expected: wanted.length, cases: [] };
for (const name of wanted) {
  const t0 = Date.now();
  let status = 'pass';
  let detail;
  try {
    if (!CASES[name]) throw new Failure(`no case ${name}`);
    detail = await CASES[name](browser);
  } catch (e) {
    status = 'fail';
    detail = e instanceof Failure ? e.message : `${e.name}: ${e.message}`;
  }
  report.cases.push({ name, status, detail, ms: Date.now() - t0 });
}
await browser.close();
const text = JSON.stringify(report);
if (opt.report) writeFileSync(opt.report, text);
console.log(text);
process.exit(report.cases.every((c) => c.status === 'pass') ? 0 : 1);
