#!/usr/bin/env node
// deploy-check.mjs: validates the Kubernetes manifests of deploy/ offline
// (`make deploy-check`; docs/operations.md, "Kubernetes").
//
//   node tools/deploy-check.mjs [--selftest] --potholed BIN KUSTOMIZATION_DIR...
//
// For each kustomization with a Deployment (deploy/base,
// deploy/overlays/example):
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
// A kustomization holding a Job (deploy/jobs/batch) is the batch: steps 1
// and 2 as above, then
//   3'. one Indexed Job whose container runs the image's entrypoint as
//      `potholed compute --ndjson --shard $(JOB_COMPLETION_INDEX)/N FILE`,
//      N being completions, parallelism at most N; a retry limit, an
//      activeDeadlineSeconds and a ttlSecondsAfterFinished; restartPolicy
//      Never with a pod failure policy; FILE a key of a ConfigMap of the
//      kustomization mounted read-only; the shards written under a
//      writable mount of a PersistentVolumeClaim of the kustomization;
//      exit 3 matched by no pod failure rule and exit 2 failing the Job;
//      the Deployment's requests, limits and securityContext;
//   4'. runs each index 0..N-1 here as its pod would, with
//      JOB_COMPLETION_INDEX set and $(...) expanded as the kubelet does, and
//      each mountPath replaced by a temporary directory (the ConfigMap's
//      files in the input's): potholed alone with the container's
//      arguments (BIN for the entrypoint) must exit 0, or 3 exactly when
//      some answer is a problem document, every answer a JSON object with
//      "line" first, the lines of its index in input order; the whole
//      command line (the shell) must exit 0 and leave that output in
//      shard-I.ndjson under the output mount.  Then the shards must answer
//      every non-blank input line exactly once, the example must give
//      both exit 0 and exit 3, and docs/operations.md's merge
//      (`cat shard-*.ndjson | sort -t: -k2,2n`) must give input order.
//      BIN must know --ndjson and --shard: without them this fails.
// Not validated: anything a cluster decides (admission, quotas, whether the
// image exists in the registry, the ingress controller's annotations,
// whether the StorageClass offers ReadWriteMany).
//
// --selftest also breaks the first rendered kustomization with a
// Deployment, and the first with a Job, in known ways, one at a time, and
// fails unless each break is caught.
//
// Output: one "ok" or "FAIL" line per check, then
// "deploy-check: N passed, M failed".  Exit status 1 when any failed, 3 on
// bad usage or a tool that cannot run.

import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { createServer } from 'node:net';
import { isDeepStrictEqual } from 'node:util';
import { dirname, join, resolve } from 'node:path';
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

// What the Deployment's and the Job's pods share: requests and limits of
// CPU and memory, and the securityContext (non-root, read-only root, no
// privilege escalation, no capability, not privileged).
function containerLimits(req, pod, c) {
  const r = c.resources ?? {};
  for (const k of ['cpu', 'memory']) {
    const conv = k === 'cpu' ? cores : bytes;
    const rq = conv(r.requests?.[k]);
    const lm = conv(r.limits?.[k]);
    req(`container: ${k} request and limit, request <= limit`, rq > 0 && lm > 0 && rq <= lm,
        `requests ${r.requests?.[k]} limits ${r.limits?.[k]}`);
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
}

// Returns [what, error or null] pairs for one rendered kustomization: the
// Job's requirements when it holds a Job, else the Deployment's.
async function requirements(objs, bin, vars) {
  if (objs.some((o) => o.kind === 'Job')) return jobRequirements(objs, bin);
  return deploymentRequirements(objs, bin, vars);
}

async function deploymentRequirements(objs, bin, vars) {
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
  containerLimits(req, pod, c);
  for (const [probe, path] of [['livenessProbe', '/livez'], ['readinessProbe', '/readyz']]) {
    const g = c[probe]?.httpGet;
    req(`container: ${probe} GET ${path} on the admin port`, g?.path === path && is(admin, g?.port) &&
        !is(http, g?.port), JSON.stringify(c[probe]));
  }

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

// ---- the batch Job ----------------------------------------------------------------

// The image's entrypoint (Dockerfile ENTRYPOINT): the path of potholed in
// the container, which the Job's command line names.
function entrypoint() {
  const m = /^ENTRYPOINT\s+\[\s*"([^"]+)"/m.exec(readFileSync(resolve(SRCDIR, 'Dockerfile'), 'utf8'));
  if (!m) die('Dockerfile: no ENTRYPOINT ["..."]');
  return m[1];
}

// $(VAR) in a container's command and args, as the kubelet expands it: a
// variable of env is replaced, another is left as written, $$ is $.
const expand = (s, env) =>
  String(s).replace(/\$\$|\$\(([A-Za-z_][A-Za-z0-9_.-]*)\)/g, (m, v) =>
    (m === '$$' ? '$' : Object.hasOwn(env, v) ? env[v] : m));

const isProblem = (d) => typeof d?.type === 'string' && typeof d?.title === 'string' &&
  typeof d?.status === 'number';

// Does a pod failure policy rule's onExitCodes match exit status code?
function matchesExit(rule, code, container) {
  const e = rule.onExitCodes;
  if (!e || (e.containerName !== undefined && e.containerName !== container)) return false;
  const inside = (e.values ?? []).includes(code);
  return e.operator === 'NotIn' ? !inside : inside;
}

// What the Job's pod runs, read off the rendered Job: the argv of the
// container ([...command, ...args], or the image's entrypoint and args),
// potholed's own argv within it (what follows the entrypoint's path), the
// --shard value, and the volumes mounted, each with its volume.
function jobShape(objs) {
  const job = objs.find((o) => o.kind === 'Job');
  const pod = job?.spec?.template?.spec ?? {};
  const c = (pod.containers ?? []).find((x) => x.name === CONTAINER);
  const ep = entrypoint();
  const argv = c ? [...(c.command ?? [ep]), ...(c.args ?? [])] : [];
  const at = argv.indexOf(ep);
  const pargs = at < 0 ? [] : argv.slice(at + 1);
  let shard;
  pargs.forEach((a, i) => {
    if (a === '--shard') shard = pargs[i + 1];
    else if (String(a).startsWith('--shard=')) shard = String(a).slice(8);
  });
  const vols = new Map((pod.volumes ?? []).map((v) => [v.name, v]));
  const mounts = (c?.volumeMounts ?? []).map((m) => ({ ...m, volume: vols.get(m.name) }));
  return { job, pod, c, ep, argv, at, pargs, shard, mounts };
}

// The mount holding path p (the longest mountPath that is p or a parent).
const mountOf = (mounts, p) => mounts.filter((m) => typeof m.mountPath === 'string' &&
  (p === m.mountPath || String(p).startsWith(m.mountPath.replace(/\/$/, '') + '/')))
  .sort((a, b) => b.mountPath.length - a.mountPath.length)[0];

// The files a configMap volume shows: key (or item path) -> contents.
function configMapFiles(objs, vol) {
  const cm = objs.find((o) => o.kind === 'ConfigMap' && o.metadata?.name === vol?.configMap?.name);
  if (!cm) return undefined;
  const data = cm.data ?? {};
  const items = vol.configMap.items;
  return new Map(items ? items.filter((it) => it.key in data).map((it) => [it.path, data[it.key]])
    : Object.entries(data));
}

async function jobRequirements(objs, bin) {
  const res = [];
  const req = (what, ok, detail) => res.push([what, ok ? null : detail || 'not so']);
  const jobs = objs.filter((o) => o.kind === 'Job');
  req('exactly one Job', jobs.length === 1, `${jobs.length} found`);
  const { job, pod, c, ep, at, pargs, shard, mounts } = jobShape(objs);
  if (!job) return res;
  req(`Job has a container named ${CONTAINER}, the only one`, c !== undefined &&
      (pod.containers ?? []).length === 1, JSON.stringify((pod.containers ?? []).map((x) => x.name)));
  if (!c) return res;
  const sp = job.spec ?? {};
  req('Job: completionMode Indexed', sp.completionMode === 'Indexed', `completionMode ${sp.completionMode}`);
  const n = sp.completions;
  req('Job: completions set, at least 1', Number.isInteger(n) && n >= 1, `completions ${n}`);
  req('Job: parallelism from 1 to completions', Number.isInteger(sp.parallelism) &&
      sp.parallelism >= 1 && sp.parallelism <= n, `parallelism ${sp.parallelism}, completions ${n}`);
  req('Job: a retry limit set (backoffLimitPerIndex or backoffLimit)',
      Number.isInteger(sp.backoffLimitPerIndex ?? sp.backoffLimit), JSON.stringify(sp.backoffLimitPerIndex));
  req('Job: activeDeadlineSeconds set', sp.activeDeadlineSeconds > 0, `${sp.activeDeadlineSeconds}`);
  req('Job: ttlSecondsAfterFinished set', sp.ttlSecondsAfterFinished >= 0, `${sp.ttlSecondsAfterFinished}`);
  const rp = pod.restartPolicy;
  req('Job: restartPolicy Never (a pod failure policy needs it), or OnFailure without one',
      rp === 'Never' || (rp === 'OnFailure' && sp.podFailurePolicy === undefined), `restartPolicy ${rp}`);
  const image = String(c.image ?? '').replace(/@.*$/, '').replace(/:[^/:]*$/, '');
  req('container: the image of potholed (the base\'s name)', image === 'potholed' || image.endsWith('/potholed'),
      `image ${c.image}`);

  // The command line: potholed compute --ndjson --shard $(JOB_COMPLETION_INDEX)/N FILE.
  req(`container: runs the image's ${ep}`, at >= 0, JSON.stringify([...(c.command ?? []), ...(c.args ?? [])]));
  req('container: potholed compute --ndjson', pargs[0] === 'compute' && pargs.includes('--ndjson'),
      JSON.stringify(pargs));
  const m = /^\$\(JOB_COMPLETION_INDEX\)\/(\d+)$/.exec(shard ?? '');
  req('container: --shard $(JOB_COMPLETION_INDEX)/N', m !== null, `--shard ${shard}`);
  const sn = m ? Number(m[1]) : Number(/\/(\d+)$/.exec(shard ?? '')?.[1]);
  req('container: the N of --shard is completions', sn === n, `--shard ${shard}, completions ${n}`);

  // The input: the last argument, a file of a ConfigMap of this
  // kustomization mounted read-only.
  const input = pargs.length > 1 ? pargs[pargs.length - 1] : undefined;
  const inMount = input && !String(input).startsWith('-') ? mountOf(mounts, input) : undefined;
  const files = inMount ? configMapFiles(objs, inMount.volume) : undefined;
  const rel = inMount ? String(input).slice(inMount.mountPath.replace(/\/$/, '').length + 1) : '';
  req('container: the input file is on a mounted volume', inMount !== undefined,
      `input ${input}, mounts ${JSON.stringify(mounts.map((x) => x.mountPath))}`);
  req('input: a ConfigMap of this kustomization, mounted read-only, holding the file',
      files !== undefined && files.has(rel) && inMount.readOnly === true,
      `volume ${JSON.stringify(inMount?.volume)}, readOnly ${inMount?.readOnly}, ` +
      `ConfigMaps ${objs.filter((o) => o.kind === 'ConfigMap').map((o) => o.metadata?.name)}`);
  const text = files?.get(rel) ?? '';
  req('input: request documents on some lines', text.split('\n').some((l) => l.trim() !== ''));

  // The output: a PersistentVolumeClaim of this kustomization, mounted
  // writable, the shards written under it.
  const script = (c.command ?? []).join('\n');
  const outMount = mounts.find((x) => x.volume?.persistentVolumeClaim && !x.readOnly &&
    script.includes(`${x.mountPath.replace(/\/$/, '')}/shard-`));
  req('output: the shards written under a writable mount of a PersistentVolumeClaim',
      outMount !== undefined, JSON.stringify(mounts));
  req('output: the claim is a PersistentVolumeClaim of this kustomization',
      outMount !== undefined && objs.some((o) => o.kind === 'PersistentVolumeClaim' &&
        o.metadata?.name === outMount.volume.persistentVolumeClaim.claimName),
      JSON.stringify(outMount?.volume));
  req('container: every volume mounted exists', mounts.every((x) => x.volume !== undefined),
      JSON.stringify(mounts.filter((x) => !x.volume).map((x) => x.name)));

  // Exit 3 (some lines are problem documents) is a batch answered: it must
  // neither fail the Job or the index nor rerun the pod (Ignore would, for
  // ever).  Exit 2 (usage) is the same on every index: fail the Job.
  const rules = sp.podFailurePolicy?.rules ?? [];
  const first = (code) => rules.find((rl) => matchesExit(rl, code, CONTAINER));
  req('podFailurePolicy: no rule on exit 3 (the pod succeeds: problems are answers)',
      first(3) === undefined, JSON.stringify(first(3)));
  req('podFailurePolicy: exit 2 (a usage error, the same on every index) fails the Job',
      first(2)?.action === 'FailJob', JSON.stringify(first(2)));
  containerLimits(req, pod, c);

  const nss = new Set(objs.map((o) => o.metadata?.namespace ?? ''));
  req('every object in one namespace', nss.size === 1, [...nss].join(', '));
  // At most 1000 indexes are run here (two processes each).
  if (at >= 0 && inMount && files && outMount && Number.isInteger(n) && n >= 1 && n <= 1000)
    res.push(...jobRuns(bin, { c, n, mounts, files, outMount, input, text, ep }));
  else req('run: each index run as its pod would', false,
    n > 1000 ? `completions ${n}: more than 1000 indexes to run here` : 'the Job is not runnable as written');
  return res;
}

// Runs the Job's pods here, one index after the other, each twice: potholed
// alone with the container's arguments (its exit status and its answers),
// and the container's whole command line (its shell included), which is
// what the kubelet runs.  JOB_COMPLETION_INDEX is set and $(...) expanded
// as the kubelet does; each mountPath is replaced by a directory of a
// temporary tree (the ConfigMap's files in the input's, the output's
// shared by every index, as the claim is) and the entrypoint by BIN.
// Once per distinct Job.
const jobRunCache = new Map();
function jobRuns(bin, shape) {
  const { c, n, mounts } = shape;
  const key = JSON.stringify([bin, c, n, mounts, [...shape.files]]);
  if (!jobRunCache.has(key)) jobRunCache.set(key, runJob(bin, shape));
  return jobRunCache.get(key);
}

function runJob(bin, { c, n, mounts, files, outMount, input, text, ep }) {
  const res = [];
  const req = (what, ok, detail) => res.push([what, ok ? null : detail || 'not so']);
  const root = mkdtempSync(join(tmpdir(), 'deploy-check-job-'));
  try {
    const dirs = mounts.map((x, i) => ({ from: x.mountPath.replace(/\/$/, ''), to: join(root, `v${i}`) }))
      .sort((a, b) => b.from.length - a.from.length);
    dirs.forEach((d) => mkdirSync(d.to));
    const inDir = dirs.find((d) => d.from === mounts.find((x) => x === mountOf(mounts, input)).mountPath.replace(/\/$/, ''));
    for (const [f, body] of files) writeFileSync(join(inDir.to, f), body);
    const outDir = dirs.find((d) => d.from === outMount.mountPath.replace(/\/$/, '')).to;
    const local = (s) => dirs.reduce((acc, d) => acc.split(`${d.from}/`).join(`${d.to}/`)
      .replace(new RegExp(`^${d.from.replace(/[.*+?^${}()|[\]\\]/g, '\\$&')}$`), d.to), s);
    const cmdEnv = {};
    for (const e of c.env ?? []) if (e.value !== undefined) cmdEnv[e.name] = e.value;

    // Without the options, every check below would fail for that one reason.
    const probe = spawnSync(bin, ['compute', '--ndjson', '--shard', '0/1', '-'],
      { input: '', encoding: 'utf8', timeout: 10000, env: { PATH: process.env.PATH ?? '/usr/bin:/bin' } });
    req('run: potholed compute knows --ndjson and --shard (an empty batch is no usage error)',
        probe.status === 0 || probe.status === 3, `exit ${probe.status}: ${(probe.stderr ?? '').trim().slice(0, 200)}`);
    if (probe.status !== 0 && probe.status !== 3) return res;

    const lines = text.split('\n');
    if (lines[lines.length - 1] === '') lines.pop();
    const wanted = lines.map((l, i) => (l.trim() === '' ? 0 : i + 1)).filter(Boolean);
    const answered = [];
    const problemLines = [];
    const statuses = [];
    for (let i = 0; i < n; i++) {
      const env = { ...cmdEnv, JOB_COMPLETION_INDEX: String(i) };
      const procEnv = { PATH: process.env.PATH ?? '/usr/bin:/bin', ...env };
      const argv = [...(c.command ?? [ep]), ...(c.args ?? [])].map((a) => local(expand(a, env)));
      const at = argv.indexOf(ep);
      const alone = spawnSync(bin, argv.slice(at + 1), { cwd: root, env: procEnv, encoding: 'utf8', timeout: 60000 });
      const out = alone.stdout ?? '';
      const err = (alone.stderr ?? '').trim().slice(0, 300);
      const docs = out.split('\n').filter((l) => l !== '').map((l) => {
        try { return { raw: l, doc: JSON.parse(l) }; } catch { return { raw: l, doc: undefined }; }
      });
      statuses.push(alone.status);
      req(`run: index ${i}: potholed exits 0 or 3 (it must know --ndjson and --shard)`,
          alone.status === 0 || alone.status === 3, `exit ${alone.status}: ${err}`);
      const problems = docs.filter((d) => isProblem(d.doc)).length;
      req(`run: index ${i}: exit 3 exactly when some answer is a problem document`,
          (alone.status === 3) === (problems > 0) && (alone.status === 0 || alone.status === 3),
          `exit ${alone.status}, ${problems} problem documents`);
      req(`run: index ${i}: every answer one JSON object a line, "line" its first member`,
          docs.every((d) => d.doc !== undefined && d.raw.startsWith('{"line":') && Number.isInteger(d.doc.line)),
          docs.find((d) => !d.raw.startsWith('{"line":'))?.raw.slice(0, 80) ?? 'not JSON');
      const nums = docs.map((d) => d.doc?.line);
      req(`run: index ${i}: the lines whose index mod ${n} is ${i}, in input order`,
          isDeepStrictEqual(nums, wanted.filter((l) => (l - 1) % n === i)), `lines ${nums.join(',')}`);
      answered.push(...nums);
      problemLines.push(...docs.filter((d) => isProblem(d.doc)).map((d) => d.doc.line));

      // The pod: the container's command line as the kubelet starts it.
      const podArgv = argv.map((a, j) => (j === at ? bin : a));
      const run = spawnSync(podArgv[0], podArgv.slice(1), { cwd: root, env: procEnv, encoding: 'utf8', timeout: 60000 });
      req(`run: index ${i}: the pod succeeds (exit 0) when potholed exits ${alone.status}`, run.status === 0,
          `exit ${run.status}: ${(run.stderr ?? '').trim().slice(0, 300)}`);
      const shardFile = join(outDir, `shard-${i}.ndjson`);
      req(`run: index ${i}: the pod writes its answers to ${outMount.mountPath.replace(/\/$/, '')}/shard-${i}.ndjson`,
          existsSync(shardFile) && readFileSync(shardFile, 'utf8') === out,
          existsSync(shardFile) ? 'not what potholed printed' : `no such file; ${readdirSync(outDir).join(' ')}`);
    }
    req('run: the example exercises exit 3 (a shard with problem lines) and exit 0', statuses.includes(3) &&
        statuses.includes(0), `exits ${statuses.join(',')}`);
    const counts = new Map();
    for (const l of answered) counts.set(l, (counts.get(l) ?? 0) + 1);
    req('run: the shards answer every non-blank input line exactly once',
        isDeepStrictEqual([...counts.keys()].sort((a, b) => a - b), wanted) &&
        [...counts.values()].every((k) => k === 1),
        `answered ${[...counts].map(([l, k]) => (k === 1 ? l : `${l}x${k}`)).join(',')}; wanted ${wanted.join(',')}`);
    // docs/operations.md's merge, run on the shards the pods wrote.
    const merge = spawnSync('sh', ['-c', 'cat shard-*.ndjson | sort -t: -k2,2n'],
      { cwd: outDir, encoding: 'utf8', env: { PATH: process.env.PATH ?? '/usr/bin:/bin', LC_ALL: 'C' } });
    const lineOf = (l) => { try { return JSON.parse(l).line; } catch { return undefined; } };
    const merged = (merge.stdout ?? '').split('\n').filter((l) => l !== '').map(lineOf);
    req('run: `cat shard-*.ndjson | sort -t: -k2,2n` gives the answers in input order',
        merge.status === 0 && isDeepStrictEqual(merged, wanted), `lines ${merged.join(',')}`);
    // And its grep of the problem documents.
    const grep = spawnSync('grep', ['^{"line":[0-9]*,"type":'], { input: merge.stdout ?? '', encoding: 'utf8' });
    const found = (grep.stdout ?? '').split('\n').filter((l) => l !== '').map(lineOf);
    req('run: `grep \'^{"line":[0-9]*,"type":\'` finds exactly the problem documents',
        isDeepStrictEqual(found, problemLines.sort((a, b) => a - b)),
        `found ${found.join(',')}, problems ${problemLines.join(',')}`);
  } finally {
    rmSync(root, { recursive: true, force: true });
  }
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
// The batch Job's breaks, on the first kustomization holding a Job.
const jct = (o) => kind(o, 'Job').spec.template.spec.containers.find((c) => c.name === CONTAINER);
const jpod = (o) => kind(o, 'Job').spec.template.spec;
const jargs = (o, f) => { const c = jct(o); c.args = f(c.args); };
const jscript = (o, f) => { const c = jct(o); c.command = c.command.map((a, i) => (i === 2 ? f(a) : a)); };
const JOB_BREAKS = [
  ['a misspelt Job field', (o) => { const s = kind(o, 'Job').spec; s.completionsMode = s.completionMode; delete s.completionMode; }],
  ['a misspelt container field', (o) => { const c = jct(o); c.volumeMount = c.volumeMounts; delete c.volumeMounts; }],
  ['completions differing from the N of --shard', (o) => { kind(o, 'Job').spec.completions = 5; }],
  ['the N of --shard differing from completions', (o) => { jargs(o, (a) => a.map((x) => x.replace(/\/\d+$/, '/3'))); }],
  ['NonIndexed mode', (o) => { kind(o, 'Job').spec.completionMode = 'NonIndexed'; }],
  ['no completionMode (NonIndexed)', (o) => { delete kind(o, 'Job').spec.completionMode; }],
  ['parallelism over completions', (o) => { kind(o, 'Job').spec.parallelism = 8; }],
  ['a fixed shard, not JOB_COMPLETION_INDEX', (o) => { jargs(o, (a) => a.map((x) => x.replace('$(JOB_COMPLETION_INDEX)', '0'))); }],
  ['the index as a shell variable the kubelet does not expand', (o) => { jargs(o, (a) => a.map((x) => x.replace('$(JOB_COMPLETION_INDEX)', '$JOB_COMPLETION_INDEX'))); }],
  ['no --shard (every pod answers every line)', (o) => { jargs(o, (a) => a.filter((x, i) => x !== '--shard' && a[i - 1] !== '--shard')); }],
  ['no --ndjson', (o) => { jargs(o, (a) => a.filter((x) => x !== '--ndjson')); }],
  ['another program than the entrypoint', (o) => { jargs(o, (a) => a.map((x) => x.replace('/usr/local/bin/potholed', '/usr/bin/potholed'))); }],
  ['the input file not in the ConfigMap', (o) => { jargs(o, (a) => a.map((x) => x.replace(/\/[^/]+\.ndjson$/, '/other.ndjson'))); }],
  ['no input ConfigMap', (o) => { o.splice(o.indexOf(kind(o, 'ConfigMap')), 1); }],
  ['no input mount', (o) => { const c = jct(o); c.volumeMounts = c.volumeMounts.filter((m) => m.readOnly !== true); }],
  ['a writable input mount', (o) => { jct(o).volumeMounts.find((m) => m.readOnly === true).readOnly = false; }],
  ['no output volume', (o) => { const p = jpod(o); p.volumes = p.volumes.filter((v) => !v.persistentVolumeClaim); }],
  ['no output mount', (o) => { const c = jct(o); c.volumeMounts = c.volumeMounts.filter((m) => m.readOnly === true); }],
  ['a read-only output mount', (o) => { jct(o).volumeMounts.find((m) => m.readOnly !== true).readOnly = true; }],
  ['the output on an emptyDir (nothing to collect)', (o) => { const v = jpod(o).volumes.find((x) => x.persistentVolumeClaim); delete v.persistentVolumeClaim; v.emptyDir = {}; }],
  ['no PersistentVolumeClaim', (o) => { o.splice(o.indexOf(kind(o, 'PersistentVolumeClaim')), 1); }],
  ['the shards written under another name', (o) => { jscript(o, (s) => s.replace('/shard-$i', '/part-$i')); }],
  ['exit 3 failing the pod (the shell passes it on)', (o) => { jscript(o, (s) => s.replace('case $status in', 'case $status in\n  3) exit 3 ;;')); }],
  ['exit 3 ignored by the pod failure policy (the index reruns for ever)', (o) => { kind(o, 'Job').spec.podFailurePolicy.rules.unshift({ action: 'Ignore', onExitCodes: { operator: 'In', values: [3] } }); }],
  ['exit 3 failing the Job', (o) => { kind(o, 'Job').spec.podFailurePolicy.rules[0].onExitCodes.values.push(3); }],
  ['exit 2 retried', (o) => { kind(o, 'Job').spec.podFailurePolicy.rules.shift(); }],
  ['restartPolicy OnFailure with a pod failure policy', (o) => { jpod(o).restartPolicy = 'OnFailure'; }],
  ['no retry limit', (o) => { delete kind(o, 'Job').spec.backoffLimitPerIndex; delete kind(o, 'Job').spec.backoffLimit; }],
  ['no activeDeadlineSeconds', (o) => { delete kind(o, 'Job').spec.activeDeadlineSeconds; }],
  ['no ttlSecondsAfterFinished', (o) => { delete kind(o, 'Job').spec.ttlSecondsAfterFinished; }],
  ['another image', (o) => { jct(o).image = 'localhost/busybox:latest'; }],
  ['privileged', (o) => { jct(o).securityContext.privileged = true; }],
  ['privilege escalation', (o) => { jct(o).securityContext.allowPrivilegeEscalation = true; }],
  ['a writable root', (o) => { jct(o).securityContext.readOnlyRootFilesystem = false; }],
  ['capabilities kept', (o) => { jct(o).securityContext.capabilities.drop = ['NET_RAW']; }],
  ['root allowed', (o) => { delete jct(o).securityContext.runAsNonRoot; delete jpod(o).securityContext.runAsNonRoot; }],
  ['running as uid 0', (o) => { jpod(o).securityContext.runAsUser = 0; }],
  ['no memory limit', (o) => { delete jct(o).resources.limits.memory; }],
  ['a second Job', (o) => { o.push({ ...structuredClone(kind(o, 'Job')), metadata: { name: 'other' } }); }],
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

// The self-test breaks the first kustomization with a Deployment (BREAKS)
// and the first with a Job (JOB_BREAKS).
const firsts = new Map();
for (const dir of dirs) {
  const objs = render(dir);
  for (const k of ['Deployment', 'Job'])
    if (!firsts.has(k) && objs.some((o) => o.kind === k)) firsts.set(k, [dir, objs]);
  group(dir, await checkSet(dir, objs, bin, vars),
    ` (${objs.map((o) => o.kind).join(', ')})`);
}
if (selftest) {
  if (firsts.size === 0)
    report('selftest: a kustomization with a Deployment or a Job to break', `none among ${dirs.join(' ')}`);
  for (const [k, breaks] of [['Deployment', BREAKS], ['Job', JOB_BREAKS]]) {
    if (!firsts.has(k)) continue;
    const [dir, first] = firsts.get(k);
    const results = [];
    for (const [name, brk] of breaks) {
      const objs = structuredClone(first);
      brk(objs);
      const caught = (await checkSet('', objs, bin, vars)).filter(([, e]) => e !== null);
      const by = caught.length ? ` (by ${caught[0][0].slice(2)}: ${String(caught[0][1]).slice(0, 100)})` : '';
      results.push([`selftest: ${name} is caught${by}`, caught.length ? null : 'every check passed']);
    }
    group(`selftest on ${dir}: each of ${breaks.length} breaks caught`, results);
  }
}
console.log(`deploy-check: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
