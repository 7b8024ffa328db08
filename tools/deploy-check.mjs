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
//      limits, liveness on /livez and readiness on /readyz on its port,
//      runAsNonRoot, readOnlyRootFilesystem, no privilege escalation, every
//      capability dropped, and terminationGracePeriodSeconds longer than the
//      preStop sleep plus POTHOLED_DRAIN_SECONDS; a Service, an HPA on CPU,
//      a PodDisruptionBudget and a NetworkPolicy that select those pods,
//      the NetworkPolicy admitting only the container's port; an Ingress,
//      if any, pointing at the Service;
//   4. checks the ConfigMap the pods read: every key is a POTHOLED_*
//      variable that `BIN --help` lists, POTHOLED_PORT is the container's
//      port, POTHOLED_BIND is 0.0.0.0, POTHOLED_THREADS is set and within
//      the CPU limit, and BIN accepts every value (it runs `BIN compute` on
//      examples/quarter-car.json with exactly that environment).
// Not validated: anything a cluster decides (admission, quotas, whether the
// image exists in the registry, the ingress controller's annotations).
//
// --selftest also breaks the rendered base in known ways, one at a time,
// and fails unless each break is caught.
//
// Output: one "ok" or "FAIL" line per check, then
// "deploy-check: N passed, M failed".  Exit status 1 when any failed, 3 on
// bad usage or a tool that cannot run.

import { spawnSync } from 'node:child_process';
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

// Returns [what, error or null] pairs for one rendered kustomization.
function requirements(objs, bin, vars) {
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
  const ports = (c.ports ?? []).filter((p) => (p.protocol ?? 'TCP') === 'TCP');
  req('container: one TCP port', ports.length === 1, JSON.stringify(c.ports));
  const port = ports[0] ?? {};
  const isPort = (p) => p === port.containerPort || (port.name !== undefined && p === port.name);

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
    req(`container: ${probe} GET ${path} on its port`, g?.path === path && isPort(g?.port),
        JSON.stringify(c[probe]));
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
  req('ConfigMap: POTHOLED_PORT is the container port', Number(env.POTHOLED_PORT) === port.containerPort,
      `POTHOLED_PORT ${env.POTHOLED_PORT}, containerPort ${port.containerPort}`);
  req('ConfigMap: POTHOLED_BIND 0.0.0.0', env.POTHOLED_BIND === '0.0.0.0', `POTHOLED_BIND ${env.POTHOLED_BIND}`);
  const threads = Number(env.POTHOLED_THREADS);
  req('ConfigMap: POTHOLED_THREADS set, at most the CPU limit (rounded up)',
      threads >= 1 && threads <= Math.ceil(cores(r.limits?.cpu)),
      `POTHOLED_THREADS ${env.POTHOLED_THREADS}, limits.cpu ${r.limits?.cpu}`);
  const run = spawnSync(bin, ['compute', 'examples/quarter-car.json'], {
    cwd: SRCDIR, encoding: 'utf8', timeout: 30000,
    env: { PATH: process.env.PATH ?? '/usr/bin:/bin', ...env },
  });
  req('ConfigMap: potholed accepts every value (compute runs with it)', run.status === 0,
      `exit ${run.status}: ${(run.stderr ?? '').trim().slice(0, 300)}`);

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
    req('Service: every port targets the container port', (svc.spec?.ports ?? []).length > 0 &&
        svc.spec.ports.every((p) => isPort(p.targetPort ?? p.port)), JSON.stringify(svc.spec?.ports));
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
    req('NetworkPolicy admits only the container port: every rule names ports, each that port',
        rules.length > 0 && rules.every((rule) => (rule.ports ?? []).length > 0 &&
          rule.ports.every((p) => isPort(p.port) && (p.protocol ?? 'TCP') === 'TCP' &&
            p.endPort === undefined)), JSON.stringify(rules));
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
  for (const [what, err] of requirements(objs, bin, vars)) out.push([`${name}: ${what}`, err]);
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
  ['no memory limit', (o) => { delete ct(o).resources.limits.memory; }],
  ['3 replicas', (o) => { kind(o, 'Deployment').spec.replicas = 3; }],
  ['another port in the NetworkPolicy', (o) => { kind(o, 'NetworkPolicy').spec.ingress[0].ports.push({ port: 9090 }); }],
  ['a NetworkPolicy rule for every port', (o) => { delete kind(o, 'NetworkPolicy').spec.ingress[0].ports; }],
  ['an HPA on memory', (o) => { kind(o, 'HorizontalPodAutoscaler').spec.metrics[0].resource.name = 'memory'; }],
  ['a PDB selecting nothing', (o) => { kind(o, 'PodDisruptionBudget').spec.selector.matchLabels = { app: 'other' }; }],
  ['a Service on another port', (o) => { kind(o, 'Service').spec.ports[0].targetPort = 9090; }],
  ['an unknown variable', (o) => { kind(o, 'ConfigMap').data.POTHOLED_THREDS = '2'; }],
  ['a value potholed refuses', (o) => { kind(o, 'ConfigMap').data.POTHOLED_CACHE_BYTES = 'lots'; }],
  ['the port differing from the container\'s', (o) => { kind(o, 'ConfigMap').data.POTHOLED_PORT = '9090'; }],
  ['threads over the CPU limit', (o) => { kind(o, 'ConfigMap').data.POTHOLED_THREADS = '8'; }],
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
