#!/usr/bin/env node
// deploy-check.mjs: validates the Kubernetes manifests of deploy/ offline
// (`make deploy-check`; docs/operations.md, "Kubernetes").
//
//   node tools/deploy-check.mjs [--selftest] --potholed BIN KUSTOMIZATION_DIR...
//
// For each kustomization (deploy/base, deploy/overlays/example):
//   1. renders it with the real kustomize: `kustomize build DIR`, or
//      `kubectl kustomize DIR` (kubectl's built-in kustomize);
//   2. validates every object against the Kubernetes OpenAPI schemas of
//      kubernetes-models 4.5.1 (Kubernetes 1.30's API) with its
//      @kubernetes-models/validate, and strictly: a field the schema does
//      not know (a typo such as readinesProbe) is an error.  The schemas
//      accept unknown fields, so strictness comes from watching which
//      fields the compiled validator reads (a Proxy): a field of a fixed
//      object that it never read is unknown.  Free-form maps (labels,
//      ConfigMap data) are enumerated by the validator and pass;
//   3. checks what the issue asks of the deployment, across the objects:
//      one Deployment of 2 replicas, whose container has requests and
//      limits, exactly two TCP ports named http and admin (different
//      numbers), liveness on /livez and readiness on /readyz on the admin
//      port, runAsNonRoot, readOnlyRootFilesystem, no privilege escalation,
//      every capability dropped, and terminationGracePeriodSeconds longer
//      than the preStop sleep plus POTHOLED_DRAIN_SECONDS; a Service, an
//      HPA on CPU, a PodDisruptionBudget and a NetworkPolicy that select
//      those pods; the Service targeting the http port only (the admin port
//      is not load-balanced); the NetworkPolicy admitting exactly the http
//      and admin ports; an Ingress, if any, pointing at the Service;
//   4. checks the ConfigMap the pods read: every key is a POTHOLED_*
//      variable that `BIN --help` lists, POTHOLED_PORT is the http port,
//      POTHOLED_ADMIN_PORT the admin port, POTHOLED_BIND is 0.0.0.0,
//      POTHOLED_THREADS and POTHOLED_WORKERS are set and within the CPU
//      limit, and BIN accepts every value: it runs `BIN compute` on
//      examples/quarter-car.json with exactly that environment, then
//      `BIN serve` with it, POTHOLED_PORT and POTHOLED_ADMIN_PORT alone
//      replaced by free ports of this machine, and checks that the admin
//      port answers GET /livez, /readyz and /metrics 200 and GET / 404,
//      that the main port answers POST /coefficients of the example with
//      what `compute` printed, and that SIGTERM stops it with status 0.
//      The runs are made once per distinct environment.
// Not validated: anything a cluster decides (admission, quotas, whether the
// image exists in the registry, the ingress controller's annotations).
//
// --selftest also breaks the rendered base in known ways, one at a time,
// and fails unless each break is caught.
//
// Output: one "ok" or "FAIL" line per check, then
// "deploy-check: N passed, M failed".  Exit status 1 when any failed, 3 on
// bad usage or a tool that cannot run.

import { spawn, spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { createServer } from 'node:net';
import { isDeepStrictEqual } from 'node:util';
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import YAML from 'yaml';

const SRCDIR = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const CONTAINER = 'potholed';

function die(msg) {
  console.error(`deploy-check: ${msg}`);
  process.exit(3);
}

// ---- rendering --------------------------------------------------------------

function have(cmd) {
  return spawnSync('sh', ['-c', `command -v ${cmd}`], { stdio: 'ignore' }).status === 0;
}

function render(dir) {
  let argv;
  if (have('kustomize')) argv = ['kustomize', 'build', dir];
  else if (have('kubectl')) argv = ['kubectl', 'kustomize', dir];
  else
    die('neither kustomize nor kubectl (with its built-in kustomize) is installed: ' +
        'install one of them to render deploy/');
  const r = spawnSync(argv[0], argv.slice(1), { encoding: 'utf8', timeout: 60000 });
  if (r.status !== 0) die(`${argv.join(' ')} failed: ${r.error ?? ''}${r.stderr}`);
  return YAML.parseAllDocuments(r.stdout).map((d) => {
    if (d.errors.length) die(`${argv.join(' ')}: ${d.errors[0].message}`);
    return d.toJS();
  });
}

// ---- schema validation, strict ------------------------------------------------

async function modelFor(apiVersion, kind) {
  const path = apiVersion.includes('/') ? apiVersion : `v1`;
  try {
    const mod = await import(`kubernetes-models/${path}`);
    return mod[kind];
  } catch {
    return undefined;
  }
}

// A proxy of value that records, for every object in it, the keys read and
// whether its keys were enumerated.
function watch(value, seen) {
  const proxies = new WeakMap();
  const wrap = (v) => {
    if (v === null || typeof v !== 'object') return v;
    if (proxies.has(v)) return proxies.get(v);
    const rec = { read: new Set(), enumerated: false };
    seen.set(v, rec);
    const p = new Proxy(v, {
      get(t, k) {
        if (typeof k === 'string') rec.read.add(k);
        return wrap(t[k]);
      },
      has(t, k) {
        if (typeof k === 'string') rec.read.add(k);
        return k in t;
      },
      ownKeys(t) {
        rec.enumerated = true;
        return Reflect.ownKeys(t);
      },
      getOwnPropertyDescriptor(t, k) {
        if (typeof k === 'string') rec.read.add(k);
        return Reflect.getOwnPropertyDescriptor(t, k);
      },
    });
    proxies.set(v, p);
    return p;
  };
  return wrap(value);
}

function unknownFields(value, seen, path, out) {
  if (value === null || typeof value !== 'object') return out;
  if (Array.isArray(value)) {
    value.forEach((x, i) => unknownFields(x, seen, `${path}[${i}]`, out));
    return out;
  }
  const rec = seen.get(value);
  // Never looked at: a free-form object (no schema to be strict with).
  if (rec === undefined) return out;
  for (const k of Object.keys(value)) {
    if (!rec.enumerated && !rec.read.has(k)) out.push(`${path}.${k}`);
    else unknownFields(value[k], seen, `${path}.${k}`, out);
  }
  return out;
}

async function schemaErrors(obj) {
  const Model = await modelFor(obj.apiVersion ?? '', obj.kind ?? '');
  if (!Model) return [`no schema for apiVersion ${obj.apiVersion} kind ${obj.kind}`];
  const seen = new Map();
  try {
    // The model's own validate function, on the watched object.
    Model.prototype.validate.call(watch(obj, seen));
  } catch (e) {
    return [e.message];
  }
  return unknownFields(obj, seen, '', []).map((f) => `unknown field ${f}`);
}

// ---- the deployment's requirements ----------------------------------------------

const seconds = (cmd) =>
  Array.isArray(cmd) && cmd.length === 2 && cmd[0] === 'sleep' && /^\d+$/.test(cmd[1])
    ? Number(cmd[1])
    : undefined;

// Kubernetes quantities: cores ("2", "500m") and bytes ("128Mi", "1G").
function cores(q) {
  const m = /^(\d+(?:\.\d+)?)(m?)$/.exec(String(q));
  return m ? Number(m[1]) / (m[2] ? 1000 : 1) : NaN;
}
function bytes(q) {
  const m = /^(\d+(?:\.\d+)?)(Ki|Mi|Gi|Ti|k|M|G|T)?$/.exec(String(q));
  const u = { Ki: 2 ** 10, Mi: 2 ** 20, Gi: 2 ** 30, Ti: 2 ** 40, k: 1e3, M: 1e6, G: 1e9, T: 1e12 };
  return m ? Number(m[1]) * (m[2] ? u[m[2]] : 1) : NaN;
}

const selects = (sel, labels) =>
  sel !== undefined &&
  sel !== null &&
  Object.keys(sel).length > 0 &&
  Object.entries(sel).every(([k, v]) => labels?.[k] === v);

// The variables `potholed --help` lists, with their defaults.
function helpVariables(bin) {
  const r = spawnSync(bin, ['--help'], { encoding: 'utf8', timeout: 10000 });
  if (r.status !== 0) die(`${bin} --help failed: ${r.error ?? r.stderr}`);
  const vars = new Map();
  for (const m of r.stdout.matchAll(/^\s+--[a-z-]+\s+(POTHOLED_[A-Z_]+)\s+(\S+)/gm))
    vars.set(m[1], m[2]);
  if (vars.size === 0) die(`${bin} --help lists no POTHOLED_ variable`);
  return vars;
}

// ---- the daemon, run with the ConfigMap's environment -------------------------

// The daemons running; killed if this script is interrupted.
const children = new Set();
for (const sig of ['SIGINT', 'SIGTERM', 'SIGHUP'])
  process.on(sig, () => {
    for (const c of children) c.kill('SIGKILL');
    process.exit(130);
  });

// A TCP port free on every interface of this machine, as the kernel picks
// one (free when asked; the daemon binds it a moment later).
function freePort() {
  return new Promise((ok, fail) => {
    const srv = createServer();
    srv.once('error', fail);
    srv.listen(0, '0.0.0.0', () => {
      const { port } = srv.address();
      srv.close(() => ok(port));
    });
  });
}

async function request(url, init = {}) {
  try {
    const r = await fetch(url, { ...init, signal: AbortSignal.timeout(10000) });
    return { status: r.status, body: await r.text() };
  } catch (e) {
    return { status: 0, body: String(e.cause ?? e) };
  }
}

// `BIN compute` on the example, then `BIN serve`, both with env; returns
// [what, error or null] pairs.  Once per distinct environment: the
// self-test's breaks mostly leave the ConfigMap as it is.
const runs = new Map();
function daemonRuns(bin, env) {
  const key = JSON.stringify([bin, Object.entries(env).sort()]);
  if (!runs.has(key)) runs.set(key, runDaemon(bin, env));
  return runs.get(key);
}

async function runDaemon(bin, env) {
  const res = [];
  const req = (what, ok, detail) => res.push([what, ok ? null : detail || 'not so']);
  const example = 'examples/quarter-car.json';
  const base = { PATH: process.env.PATH ?? '/usr/bin:/bin', ...env };
  const run = spawnSync(bin, ['compute', example], { cwd: SRCDIR, encoding: 'utf8', timeout: 30000, env: base });
  req('ConfigMap: potholed accepts every value (compute runs with it)', run.status === 0,
      `exit ${run.status}: ${(run.stderr ?? '').trim().slice(0, 300)}`);
  let expected;
  try {
    expected = JSON.parse(run.stdout);
  } catch {
    expected = undefined;
  }

  // serve, on free ports instead of the pod's (which this machine may be
  // using): POTHOLED_PORT 0 (the daemon picks one and logs it) and, when
  // the ConfigMap sets an admin port, another free one.  Every other
  // setting, POTHOLED_BIND among them, is the pod's.
  const admin = Number(env.POTHOLED_ADMIN_PORT ?? 0) > 0 ? await freePort() : 0;
  const child = spawn(bin, ['serve'], {
    cwd: SRCDIR, env: { ...base, POTHOLED_PORT: '0', POTHOLED_ADMIN_PORT: String(admin) },
    stdio: ['ignore', 'ignore', 'pipe'],
  });
  children.add(child);
  let log = '';
  let exit;
  const exited = new Promise((ok) => child.on('exit', (code, sig) => ok((exit = sig ?? code))));
  child.stderr.setEncoding('utf8');
  child.stderr.on('data', (d) => { log += d; });
  const tail = () => log.trim().split('\n').slice(-3).join(' | ').slice(0, 400);
  try {
    // "listening on ADDR:PORT" comes last, once the admin port listens too.
    const deadline = Date.now() + 10000;
    let main;
    while (exit === undefined && Date.now() < deadline &&
           !(main = /listening on (\d+\.\d+\.\d+\.\d+):(\d+)(?=\D)/.exec(log)))
      await new Promise((ok) => setTimeout(ok, 50));
    req('ConfigMap: potholed serve starts with it', exit === undefined && main,
        exit === undefined ? `not listening after 10 s: ${tail()}` : `exit ${exit}: ${tail()}`);
    if (exit !== undefined || !main) return res;
    const up = admin > 0 && log.includes(`admin port listening on ${admin}`);
    req('ConfigMap: serve listens on the admin port too', up, `admin port ${admin}: ${tail()}`);
    req(`ConfigMap: serve listens on POTHOLED_BIND (${env.POTHOLED_BIND})`,
        main[1] === (env.POTHOLED_BIND ?? '127.0.0.1'), `listening on ${main[1]}`);
    const host = (addr) => (addr === '0.0.0.0' ? '127.0.0.1' : addr);
    const adminUrl = `http://${host(main[1])}:${admin}`;
    const mainUrl = `http://${host(main[1])}:${main[2]}`;
    if (up) {
      for (const path of ['/livez', '/readyz', '/metrics']) {
        const r = await request(adminUrl + path);
        req(`serve: the admin port answers GET ${path} 200`, r.status === 200 &&
            (path !== '/metrics' || r.body.includes('potholed_requests_total')),
            `${r.status} ${r.body.slice(0, 200)}`);
      }
      const notFound = await request(`${adminUrl}/`);
      req('serve: the admin port answers nothing else (GET / 404)', notFound.status === 404,
          `${notFound.status} ${notFound.body.slice(0, 200)}`);
    }
    const r = await request(`${mainUrl}/coefficients`, {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: readFileSync(resolve(SRCDIR, example)),
    });
    let got;
    try {
      got = JSON.parse(r.body);
      delete got.cache;
    } catch {
      got = undefined;
    }
    req(`serve: the main port answers POST /coefficients of ${example} 200, as compute does`,
        r.status === 200 && expected !== undefined && isDeepStrictEqual(got, expected),
        `${r.status} ${r.body.slice(0, 200)}`);
    const drain = Number(env.POTHOLED_DRAIN_SECONDS ?? 10);
    child.kill('SIGTERM');
    let timer;
    await Promise.race([exited, new Promise((ok) => { timer = setTimeout(ok, (drain + 5) * 1000); })]);
    clearTimeout(timer);
    req('serve: SIGTERM stops it with status 0, within POTHOLED_DRAIN_SECONDS', exit === 0,
        exit === undefined ? `still running ${drain + 5} s after SIGTERM` : `exit ${exit}: ${tail()}`);
  } finally {
    if (exit === undefined) {
      child.kill('SIGKILL');
      await exited;
    }
    children.delete(child);
  }
  return res;
}

// Returns [what, error or null] pairs for one rendered kustomization.
async function requirements(objs, bin, vars) {
  const res = [];
  const req = (what, ok, detail) => res.push([what, ok ? null : detail || 'not so']);
  const of = (kind) => objs.filter((o) => o.kind === kind);
  const one = (kind) => {
    const l = of(kind);
    req(`exactly one ${kind}`, l.length === 1, `${l.length} found`);
    return l[0];
  };

  const dep = one('Deployment');
  if (!dep) return res;
  const pod = dep.spec?.template?.spec ?? {};
  const labels = dep.spec?.template?.metadata?.labels ?? {};
  const c = (pod.containers ?? []).find((x) => x.name === CONTAINER);
  req(`Deployment has a container named ${CONTAINER}`, c !== undefined);
  if (!c) return res;
  req('Deployment: 2 replicas', dep.spec.replicas === 2, `replicas ${dep.spec.replicas}`);
  req('Deployment: its selector selects its pods', selects(dep.spec.selector?.matchLabels, labels));
  // Two ports: http, the API, and admin, the probes' and the scrape's.
  const ports = c.ports ?? [];
  const tcp = ports.filter((p) => (p.protocol ?? 'TCP') === 'TCP');
  req('container: exactly two ports, TCP, named http and admin', ports.length === 2 &&
      tcp.length === 2 && tcp.some((p) => p.name === 'http') && tcp.some((p) => p.name === 'admin'),
      JSON.stringify(c.ports));
  const http = tcp.find((p) => p.name === 'http') ?? {};
  const admin = tcp.find((p) => p.name === 'admin') ?? {};
  req('container: the http and admin ports are different numbers', http.containerPort !== undefined &&
      admin.containerPort !== undefined && http.containerPort !== admin.containerPort,
      `http ${http.containerPort}, admin ${admin.containerPort}`);
  // p names the port pt, by number or by name.
  const is = (pt, p) => p !== undefined && pt.containerPort !== undefined &&
    (p === pt.containerPort || (pt.name !== undefined && p === pt.name));

  const r = c.resources ?? {};
  for (const k of ['cpu', 'memory']) {
    const conv = k === 'cpu' ? cores : bytes;
    const rq = conv(r.requests?.[k]);
    const lm = conv(r.limits?.[k]);
    req(`container: ${k} request and limit, request <= limit`, rq > 0 && lm > 0 && rq <= lm,
        `requests ${r.requests?.[k]} limits ${r.limits?.[k]}`);
  }
  for (const [probe, path] of [['livenessProbe', '/livez'], ['readinessProbe', '/readyz']]) {
    const g = c[probe]?.httpGet;
    req(`container: ${probe} GET ${path} on the admin port`, g?.path === path && is(admin, g?.port) &&
        !is(http, g?.port), JSON.stringify(c[probe]));
  }
  const psc = pod.securityContext ?? {};
  const csc = c.securityContext ?? {};
  req('runAsNonRoot', csc.runAsNonRoot === true || (csc.runAsNonRoot === undefined && psc.runAsNonRoot === true));
  const uid = csc.runAsUser ?? psc.runAsUser;
  req('runAsUser, when set, is not 0', uid === undefined || uid !== 0, `runAsUser ${uid}`);
  req('readOnlyRootFilesystem', csc.readOnlyRootFilesystem === true);
  req('allowPrivilegeEscalation false', csc.allowPrivilegeEscalation === false);
  req('capabilities drop ALL', (csc.capabilities?.drop ?? []).includes('ALL'),
      JSON.stringify(csc.capabilities));
  req('no capability added', (csc.capabilities?.add ?? []).length === 0);
  req('not privileged', csc.privileged !== true);

  // The ConfigMap the container reads its settings from.
  const refs = (c.envFrom ?? []).map((e) => e.configMapRef?.name).filter(Boolean);
  const cms = of('ConfigMap').filter((m) => refs.includes(m.metadata?.name));
  req('container: envFrom a ConfigMap of this kustomization', cms.length === 1,
      `envFrom ${JSON.stringify(refs)}, ConfigMaps ${of('ConfigMap').map((m) => m.metadata?.name)}`);
  const env = Object.assign({}, ...cms.map((m) => m.data ?? {}));
  for (const e of c.env ?? []) if (e.value !== undefined) env[e.name] = e.value;
  const unknown = Object.keys(env).filter((k) => !vars.has(k));
  req('ConfigMap: every key is a variable of `potholed --help`', unknown.length === 0,
      `unknown: ${unknown.join(', ')}`);
  req('ConfigMap: POTHOLED_PORT is the http port', Number(env.POTHOLED_PORT) === http.containerPort,
      `POTHOLED_PORT ${env.POTHOLED_PORT}, http containerPort ${http.containerPort}`);
  req('ConfigMap: POTHOLED_ADMIN_PORT is the admin port, not POTHOLED_PORT',
      Number(env.POTHOLED_ADMIN_PORT) === admin.containerPort &&
      Number(env.POTHOLED_ADMIN_PORT) !== Number(env.POTHOLED_PORT),
      `POTHOLED_ADMIN_PORT ${env.POTHOLED_ADMIN_PORT}, admin containerPort ${admin.containerPort}, ` +
      `POTHOLED_PORT ${env.POTHOLED_PORT}`);
  req('ConfigMap: POTHOLED_BIND 0.0.0.0', env.POTHOLED_BIND === '0.0.0.0', `POTHOLED_BIND ${env.POTHOLED_BIND}`);
  for (const v of ['POTHOLED_THREADS', 'POTHOLED_WORKERS']) {
    const n = Number(env[v]);
    req(`ConfigMap: ${v} set, at most the CPU limit (rounded up)`,
        n >= 1 && n <= Math.ceil(cores(r.limits?.cpu)), `${v} ${env[v]}, limits.cpu ${r.limits?.cpu}`);
  }
  res.push(...(await daemonRuns(bin, env)));

  const drain = Number(env.POTHOLED_DRAIN_SECONDS ?? vars.get('POTHOLED_DRAIN_SECONDS'));
  const pre = c.lifecycle?.preStop;
  const sleep = pre === undefined ? 0 : pre.sleep?.seconds ?? seconds(pre.exec?.command);
  req('preStop, if any, is a sleep of known length', sleep !== undefined, JSON.stringify(pre));
  const grace = pod.terminationGracePeriodSeconds ?? 30;
  req(`terminationGracePeriodSeconds > preStop sleep + POTHOLED_DRAIN_SECONDS`,
      grace > (sleep ?? 0) + drain, `${grace} <= ${sleep} + ${drain}`);

  const svc = one('Service');
  if (svc) {
    req('Service selects the pods', selects(svc.spec?.selector, labels), JSON.stringify(svc.spec?.selector));
    req('Service: every port targets the http port, none the admin port', (svc.spec?.ports ?? []).length > 0 &&
        svc.spec.ports.every((p) => is(http, p.targetPort ?? p.port) && !is(admin, p.targetPort ?? p.port)),
        JSON.stringify(svc.spec?.ports));
  }
  const hpa = one('HorizontalPodAutoscaler');
  if (hpa) {
    const t = hpa.spec?.scaleTargetRef ?? {};
    req('HPA scales the Deployment', t.kind === 'Deployment' && t.apiVersion === 'apps/v1' &&
        t.name === dep.metadata?.name, JSON.stringify(t));
    req('HPA on CPU utilization', (hpa.spec?.metrics ?? []).some((m) => m.type === 'Resource' &&
        m.resource?.name === 'cpu' && m.resource?.target?.type === 'Utilization'),
        JSON.stringify(hpa.spec?.metrics));
    req('HPA: minReplicas >= 2, <= maxReplicas', (hpa.spec?.minReplicas ?? 1) >= 2 &&
        hpa.spec.minReplicas <= hpa.spec.maxReplicas, `${hpa.spec?.minReplicas}..${hpa.spec?.maxReplicas}`);
  }
  const pdb = one('PodDisruptionBudget');
  if (pdb) {
    req('PodDisruptionBudget selects the pods', selects(pdb.spec?.selector?.matchLabels, labels));
    const { maxUnavailable: mu, minAvailable: ma } = pdb.spec ?? {};
    req('PodDisruptionBudget lets a node drain proceed with 2 replicas',
        (typeof mu === 'number' && mu >= 1) || (typeof ma === 'number' && ma < 2),
        `maxUnavailable ${mu} minAvailable ${ma}`);
  }
  const np = one('NetworkPolicy');
  if (np) {
    const sp = np.spec ?? {};
    req('NetworkPolicy selects the pods', selects(sp.podSelector?.matchLabels, labels));
    req('NetworkPolicy governs Ingress', (sp.policyTypes ?? ['Ingress']).includes('Ingress'));
    const rules = sp.ingress ?? [];
    const admitted = rules.flatMap((rule) => rule.ports ?? []);
    req('NetworkPolicy admits only the http and admin ports: every rule names ports, each one of them',
        rules.length > 0 && rules.every((rule) => (rule.ports ?? []).length > 0 &&
          rule.ports.every((p) => (is(http, p.port) || is(admin, p.port)) &&
            (p.protocol ?? 'TCP') === 'TCP' && p.endPort === undefined)), JSON.stringify(rules));
    req('NetworkPolicy admits both the http and the admin port',
        admitted.some((p) => is(http, p.port)) && admitted.some((p) => is(admin, p.port)),
        JSON.stringify(rules));
  }
  for (const ing of of('Ingress')) {
    const backs = (ing.spec?.rules ?? []).flatMap((rl) => rl.http?.paths ?? []).map((p) => p.backend?.service);
    req(`Ingress ${ing.metadata?.name} routes to the Service's port`, backs.length > 0 && backs.every((b) =>
      b?.name === svc?.metadata?.name && (svc?.spec?.ports ?? []).some((p) =>
        (b.port?.name !== undefined && b.port.name === p.name) || b.port?.number === p.port)),
        JSON.stringify(backs));
  }
  const nss = new Set(objs.map((o) => o.metadata?.namespace ?? ''));
  req('every object in one namespace', nss.size === 1, [...nss].join(', '));
  return res;
}

async function checkSet(name, objs, bin, vars) {
  const out = [];
  for (const o of objs) {
    const errs = await schemaErrors(o);
    out.push([`${name}: ${o.kind}/${o.metadata?.name} matches the Kubernetes schema, strictly`,
      errs.length ? errs.join('; ') : null]);
  }
  for (const [what, err] of await requirements(objs, bin, vars)) out.push([`${name}: ${what}`, err]);
  return out;
}

// ---- the self-test: each break must be caught --------------------------------------

const BREAKS = [
  ['a misspelt field', (o) => { const c = ct(o); c.readinesProbe = c.readinessProbe; delete c.readinessProbe; }],
  ['a misspelt top-level field', (o) => { const d = kind(o, 'Deployment'); d.specs = d.spec; }],
  ['a misspelt metadata field', (o) => { const s = kind(o, 'Service'); s.metadata.lables = s.metadata.labels; }],
  ['a wrong type', (o) => { ct(o).ports[0].containerPort = '8080'; }],
  ['a bad quantity', (o) => { ct(o).resources.limits.memory = '256 MB'; }],
  ['a writable root', (o) => { ct(o).securityContext.readOnlyRootFilesystem = false; }],
  ['privilege escalation', (o) => { delete ct(o).securityContext.allowPrivilegeEscalation; }],
  ['capabilities kept', (o) => { ct(o).securityContext.capabilities.drop = ['NET_RAW']; }],
  ['root allowed', (o) => { delete ct(o).securityContext.runAsNonRoot; delete kind(o, 'Deployment').spec.template.spec.securityContext.runAsNonRoot; }],
  ['a short grace period', (o) => { kind(o, 'Deployment').spec.template.spec.terminationGracePeriodSeconds = 12; }],
  ['liveness on /readyz', (o) => { ct(o).livenessProbe.httpGet.path = '/readyz'; }],
  ['liveness on the http port', (o) => { ct(o).livenessProbe.httpGet.port = 'http'; }],
  ['readiness on the http port, by number', (o) => { ct(o).readinessProbe.httpGet.port = 8080; }],
  ['readiness on a port of no name', (o) => { ct(o).readinessProbe.httpGet.port = 9100; }],
  ['no admin port on the container', (o) => { const c = ct(o); c.ports = c.ports.filter((p) => p.name !== 'admin'); }],
  ['a third container port', (o) => { ct(o).ports.push({ name: 'debug', containerPort: 6060, protocol: 'TCP' }); }],
  ['the admin port misnamed', (o) => { ct(o).ports.find((p) => p.name === 'admin').name = 'metrics'; }],
  ['a UDP admin port', (o) => { ct(o).ports.find((p) => p.name === 'admin').protocol = 'UDP'; }],
  ['the admin containerPort equal to the http one', (o) => { ct(o).ports.find((p) => p.name === 'admin').containerPort = 8080; kind(o, 'ConfigMap').data.POTHOLED_ADMIN_PORT = '8080'; }],
  ['no memory limit', (o) => { delete ct(o).resources.limits.memory; }],
  ['3 replicas', (o) => { kind(o, 'Deployment').spec.replicas = 3; }],
  ['another port in the NetworkPolicy', (o) => { kind(o, 'NetworkPolicy').spec.ingress[0].ports.push({ port: 9100 }); }],
  ['a NetworkPolicy without the admin port', (o) => { const n = kind(o, 'NetworkPolicy'); n.spec.ingress = n.spec.ingress.filter((rl) => !rl.ports.some((p) => p.port === 9090 || p.port === 'admin')); }],
  ['a NetworkPolicy without the http port', (o) => { const n = kind(o, 'NetworkPolicy'); n.spec.ingress = n.spec.ingress.filter((rl) => !rl.ports.some((p) => p.port === 8080 || p.port === 'http')); }],
  ['a NetworkPolicy port range', (o) => { kind(o, 'NetworkPolicy').spec.ingress[0].ports[0].endPort = 9090; }],
  ['a NetworkPolicy rule for every port', (o) => { delete kind(o, 'NetworkPolicy').spec.ingress[0].ports; }],
  ['an HPA on memory', (o) => { kind(o, 'HorizontalPodAutoscaler').spec.metrics[0].resource.name = 'memory'; }],
  ['a PDB selecting nothing', (o) => { kind(o, 'PodDisruptionBudget').spec.selector.matchLabels = { app: 'other' }; }],
  ['a Service on another port', (o) => { kind(o, 'Service').spec.ports[0].targetPort = 8081; }],
  ['a Service targeting the admin port', (o) => { kind(o, 'Service').spec.ports[0].targetPort = 'admin'; }],
  ['a Service targeting the admin port by number', (o) => { kind(o, 'Service').spec.ports[0].targetPort = 9090; }],
  ['a Service port for the admin port too', (o) => { kind(o, 'Service').spec.ports.push({ name: 'admin', port: 9090, targetPort: 'admin', protocol: 'TCP' }); }],
  ['an unknown variable', (o) => { kind(o, 'ConfigMap').data.POTHOLED_THREDS = '2'; }],
  ['a value potholed refuses', (o) => { kind(o, 'ConfigMap').data.POTHOLED_CACHE_BYTES = 'lots'; }],
  ['the port differing from the container\'s', (o) => { kind(o, 'ConfigMap').data.POTHOLED_PORT = '8081'; }],
  ['the port being the admin port', (o) => { kind(o, 'ConfigMap').data.POTHOLED_PORT = '9090'; }],
  ['the admin port equal to the http port', (o) => { kind(o, 'ConfigMap').data.POTHOLED_ADMIN_PORT = '8080'; }],
  ['the admin port differing from the container\'s', (o) => { kind(o, 'ConfigMap').data.POTHOLED_ADMIN_PORT = '9091'; }],
  ['no admin listener', (o) => { delete kind(o, 'ConfigMap').data.POTHOLED_ADMIN_PORT; }],
  ['threads over the CPU limit', (o) => { kind(o, 'ConfigMap').data.POTHOLED_THREADS = '8'; }],
  ['workers over the CPU limit', (o) => { kind(o, 'ConfigMap').data.POTHOLED_WORKERS = '4'; }],
  ['workers unset (one per CPU of the node)', (o) => { delete kind(o, 'ConfigMap').data.POTHOLED_WORKERS; }],
  ['no PodDisruptionBudget', (o) => { o.splice(o.indexOf(kind(o, 'PodDisruptionBudget')), 1); }],
];
function kind(objs, k) { return objs.find((o) => o.kind === k); }
function ct(objs) { return kind(objs, 'Deployment').spec.template.spec.containers.find((c) => c.name === CONTAINER); }

// ---- main ---------------------------------------------------------------------

const args = process.argv.slice(2);
let bin;
let selftest = false;
let verbose = false;
const dirs = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--potholed') bin = args[++i];
  else if (args[i] === '--selftest') selftest = true;
  else if (args[i] === '-v' || args[i] === '--verbose') verbose = true;
  else dirs.push(args[i]);
}
if (!bin || dirs.length === 0)
  die('usage: node tools/deploy-check.mjs [--selftest] --potholed BIN KUSTOMIZATION_DIR...');
bin = resolve(bin);
const vars = helpVariables(bin);

let passed = 0;
let failed = 0;
// Failures always, passes with -v; each group ends with a summary line.
const report = (what, err) => {
  if (err === null) {
    passed++;
    if (verbose) console.log(`ok   - ${what}`);
  } else {
    failed++;
    console.log(`FAIL - ${what}: ${err}`);
  }
};
const group = (name, results, extra = '') => {
  const bad = results.filter(([, e]) => e !== null).length;
  for (const [what, err] of results) report(what, err);
  console.log(`${bad ? 'FAIL' : 'ok  '} - ${name}: ${results.length - bad} of ${results.length} checks${extra}`);
};

let first;
for (const dir of dirs) {
  const objs = render(dir);
  first ??= objs;
  group(dir, await checkSet(dir, objs, bin, vars),
    ` (${objs.map((o) => o.kind).join(', ')})`);
}
if (selftest) {
  const results = [];
  for (const [name, brk] of BREAKS) {
    const objs = structuredClone(first);
    brk(objs);
    const caught = (await checkSet('', objs, bin, vars)).filter(([, e]) => e !== null);
    const by = caught.length ? ` (by ${caught[0][0].slice(2)}: ${String(caught[0][1]).slice(0, 100)})` : '';
    results.push([`selftest: ${name} is caught${by}`, caught.length ? null : 'every check passed']);
  }
  group(`selftest on ${dirs[0]}: each of ${BREAKS.length} breaks caught`, results);
}
console.log(`deploy-check: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
