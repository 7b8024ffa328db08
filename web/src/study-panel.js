// study-panel: the study tab.  One member of a vehicle of the fleet (or
// several at once: both axles' suspension) takes a range of values, and the
// daemon's parameter study (docs/api.md, "POST /studies") answers each
// value's natural frequencies and per-mode loads: the paper's Fig. 12 is
// one click away.  mount(root) builds it; it reads the scenario from ctx
// (context.js) and redoes its study when the scenario is computed again.
// Every number drawn is the API's.

import './study-panel.css';
import { h, field, select, fmt, newId } from './dom.js';
import { ctx } from './context.js';
import { study, ApiError } from './api.js';
import { FieldMap, numberOf } from './request.js';
import { plot, clearPlots } from './plots.js';
import { csvButton } from './export.js';
import { modeNames } from './modes.js';
import { PRESETS } from './presets.js';
import { units } from './units.js';

const QUARTER = [
  ['sprung_mass', 'Sprung mass', 'kg'],
  ['unsprung_mass', 'Unsprung mass', 'kg'],
  ['suspension_stiffness', 'Suspension stiffness', 'N/m'],
  ['tire_stiffness', 'Tyre stiffness', 'N/m'],
];
const AXLE = [
  ['suspension_stiffness', 'Suspension stiffness', 'N/m'],
  ['tire_stiffness', 'Tyre stiffness', 'N/m'],
  ['unsprung_mass', 'Unsprung mass', 'kg'],
  // Every axle at one position makes no vehicle: position is per axle only.
  ['position', 'Position from the centre of mass, forward +', 'm', false],
];
// Short names of the presets, for the marks of the fleet's values.
const TAGS = {
  'quarter-steel': 'steel', 'quarter-air': 'air', 'half-car': 'half car', 'truck-3': 'truck', 'tractor-semitrailer': 'tractor',
};
// The scenario of the paper's Fig. 12 and its study (examples/study-air-steel.json):
// 2e6 to 8e6 N/m is the default range of the steel suspension's 8e6, so
// the range is not fixed (it follows another member chosen afterwards).
const FIG12 = {
  scenario: {
    vehicles: [{ preset: 'quarter-steel' }, { preset: 'quarter-air' }],
    road: [{ shape: 'cosine', depth: 0.01, width: 1.2, offset: 0 }],
    speed: 20,
  },
  study: { vehicle: 'A', pointers: ['/vehicle/suspension_stiffness'], label: 'Suspension stiffness', from: '2e6', to: '8e6', points: '7', scale: 'linear', typed: false },
};

// The number pointer p names in doc, or undefined (RFC 6901).
function resolve(doc, p) {
  let cur = doc;
  for (const tok of p.split('/').slice(1)) {
    const k = tok.replace(/~1/g, '/').replace(/~0/g, '~');
    if (cur === null || typeof cur !== 'object' || !(k in cur)) return undefined;
    cur = cur[k];
  }
  return typeof cur === 'number' ? cur : undefined;
}

// The members a study can vary in vehicle v: [{key, label, unit,
// pointers}], several pointers for members varied together.
export function membersOf(v) {
  const out = [];
  let group = '';
  const add = (label, unit, pointers) => out.push({ key: pointers.join(' '), label, unit, pointers, group });
  const axles = v.axles ?? [];
  const together = (list, what) => {
    for (const [k, label, unit, joint] of AXLE) {
      if (joint === false || list.length < 2) continue;
      add(`${label}, ${what}`, unit, list.map((i) => `/vehicle/axles/${i}/${k}`));
    }
  };
  const each = (suffix = () => '') => axles.forEach((a, i) => {
    group = `Axle ${i + 1}${suffix(a)}`;
    for (const [k, label, unit] of AXLE) add(`Axle ${i + 1}${suffix(a)}: ${label.toLowerCase()}`, unit, [`/vehicle/axles/${i}/${k}`]);
  });
  if (v.model === 'quarter_car') {
    for (const [k, label, unit] of QUARTER) add(label, unit, [`/vehicle/${k}`]);
  } else if (v.model === 'rigid_body') {
    group = 'Body';
    add('Body mass', 'kg', ['/vehicle/mass']);
    add('Body pitch inertia', 'kg m²', ['/vehicle/pitch_inertia']);
    group = 'Axles together';
    together(axles.map((a, i) => i), axles.length === 2 ? 'both axles' : `all ${axles.length} axles`);
    each();
  } else if (v.model === 'articulated') {
    group = 'Tractor and trailer';
    add('Tractor mass', 'kg', ['/vehicle/tractor/mass']);
    add('Tractor pitch inertia', 'kg m²', ['/vehicle/tractor/pitch_inertia']);
    add('Trailer mass', 'kg', ['/vehicle/trailer/mass']);
    add('Trailer pitch inertia', 'kg m²', ['/vehicle/trailer/pitch_inertia']);
    group = 'Axles together';
    for (const body of ['tractor', 'trailer']) {
      together(axles.flatMap((a, i) => (a.body === body ? [i] : [])), `all ${body} axles`);
    }
    each((a) => ` (${a.body})`);
  }
  return out.filter((m) => m.pointers.every((p) => resolve({ vehicle: v }, p) !== undefined));
}

const MODELS = { quarter_car: 'a quarter car', rigid_body: 'a rigid body on axles', articulated: 'a tractor with semitrailer', matrices: 'given by its matrices' };

// The unit of an entry of a matrices vehicle, by its matrix.
function matrixUnit(p = '') {
  const m = p.split('/')[2];
  return { mass: 'kg', free_stiffness: 'N/m', contact_stiffness: 'N/m', contact_positions: 'm' }[m] ?? 'SI';
}

// A value for a text field: 2e6 rather than 2000000.
function short(v) {
  if (!Number.isFinite(v)) return '';
  const r = Number(v.toPrecision(6));
  if (r !== 0 && (Math.abs(r) >= 1e5 || Math.abs(r) < 1e-3)) {
    const [m, e] = r.toExponential().split('e');
    return `${m}e${Number(e)}`;
  }
  return String(r);
}

// A number for the page: 8e6 rather than 8000000 (as the fields take it),
// fmt's significant digits otherwise.
function num(v) {
  if (typeof v === 'number' && Number.isFinite(v) && Math.abs(v) >= 1e6) {
    const [m, e] = Number(v.toPrecision(6)).toExponential().split('e');
    return `${m}e${Number(e)}`;
  }
  return fmt(v);
}

// The preset vehicle document v is, or null.
function presetOf(v) {
  const s = JSON.stringify(v);
  return Object.keys(PRESETS).find((k) => JSON.stringify(PRESETS[k].vehicle) === s) ?? null;
}

export function mount(root) {
  root.classList.add('study');
  root.dataset.state = 'idle';
  root.dataset.generation = '0';

  // What the form says, and whether a result was shown: the shared state.
  let state = { vehicle: 'A', pointers: null, from: '', to: '', points: '7', scale: 'linear', typed: false, shown: false };
  let gen = 0;
  let last = null; // {body, res, run, member}
  // A study was asked for (shown or refused): a new scenario asks again.
  let asked = false;

  const fig12 = h('button', { type: 'button', class: 'fig12', dataset: { test: 'study-fig12' } }, 'Fig. 12: steel against air suspension');
  const intro = h('p', { class: 'help' }, 'Vary one member of a vehicle of the scenario (or the same member of several axles together) ' +
    'and see how its natural frequencies and the load each mode puts on each tyre change. ',
  'The vehicle must have no dampers: the loads per mode are those of the undamped modes.');
  const note = h('p', { class: 'note', dataset: { test: 'study-note' } });

  const vehicleSel = select('Vehicle', [['A', 'A']], 'A');
  const hint = h('span', { class: 'error', id: newId('hint'), dataset: { test: 'study-hint' } });
  vehicleSel.input.setAttribute('aria-describedby', `${vehicleSel.error.id} ${hint.id}`);
  vehicleSel.wrap.append(hint);
  const memberSel = select('Member to vary', [], '');
  const pointerField = field('Members to vary (JSON Pointers, separated by spaces)', { inputmode: 'text', help: 'such as /vehicle/contact_stiffness/0/0' });
  const from = field('From', {});
  const to = field('To', {});
  const points = field('Points', { value: '7', inputmode: 'numeric' });
  const scale = select('Spacing', [['linear', 'linear'], ['log', 'logarithmic']], 'linear');
  const runButton = h('button', { type: 'submit', dataset: { test: 'study-run' } }, 'Run the study');
  const formError = h('p', { class: 'error', 'data-role': 'error' });
  const form = h('form', { class: 'study-form', novalidate: true },
    h('div', { class: 'study-grid' }, vehicleSel.wrap, memberSel.wrap, pointerField.wrap, from.wrap, to.wrap, points.wrap, scale.wrap),
    h('div', { class: 'actions' }, runButton), formError);
  const out = h('div', { class: 'study-out' });
  const status = h('p', { class: 'note', role: 'status', dataset: { test: 'study-status' } });
  root.append(h('div', { class: 'quick' }, fig12), intro, note, form, status, out);

  // The member's unit, for the range fields' labels.
  const setUnits = (unit) => {
    for (const f of [from, to]) {
      const span = f.wrap.querySelector('label .unit') ?? f.wrap.querySelector('label').appendChild(h('span', { class: 'unit' }));
      span.textContent = unit ? ` (${unit})` : '';
    }
  };

  const runOf = (name) => ctx.last?.runs.find((r) => r.name === name);
  const isMatrices = (run) => run?.body.vehicle.model === 'matrices';

  // The member chosen now: {label, unit, pointers} or null.
  function chosenMember() {
    const run = runOf(vehicleSel.input.value);
    if (!run) return null;
    if (isMatrices(run)) {
      const pointers = pointerField.input.value.trim().split(/[\s,]+/).filter(Boolean);
      return { key: pointers.join(' '), label: pointers.join(', ') || 'entry', unit: matrixUnit(pointers[0]), pointers };
    }
    return membersOf(run.body.vehicle).find((m) => m.key === memberSel.input.value) ?? null;
  }

  // The range by default: from a quarter of the member's value to the value.
  function defaultRange() {
    const run = runOf(vehicleSel.input.value);
    const m = chosenMember();
    const v = m && run ? resolve(run.body, m.pointers[0]) : undefined;
    if (v === undefined) return;
    const [a, b] = v > 0 ? [v / 4, v] : v < 0 ? [v, v / 4] : [-1, 1];
    from.input.value = short(a);
    to.input.value = short(b);
  }

  // Rebuilds the vehicle and member choices from ctx.last and state.
  // Returns false when what state names is not in the scenario (said in
  // the note).
  // keep: the range of a study shown stays (the scenario was computed
  // again: the same study of the new vehicle); a typed range always stays.
  function refreshForm(keep = true) {
    hint.textContent = '';
    if (!ctx.last) {
      note.textContent = 'Compute the scenario first: a study varies a member of one of its vehicles.';
      form.hidden = true;
      clearPlots(out);
      out.replaceChildren();
      return false;
    }
    form.hidden = false;
    const names = ctx.last.runs.map((r) => r.name);
    const notes = [];
    const fellBack = !names.includes(state.vehicle);
    if (fellBack) {
      if (state.shown) notes.push(`Vehicle ${state.vehicle} is no longer in the scenario: the study is of vehicle A.`);
      state.vehicle = 'A';
    }
    vehicleSel.input.replaceChildren(...ctx.last.runs.map((r) => {
      const tag = TAGS[presetOf(r.body.vehicle)];
      return h('option', { value: r.name, selected: r.name === state.vehicle }, tag ? `${r.name} (${tag})` : r.name);
    }));
    vehicleSel.input.value = state.vehicle;
    const run = runOf(state.vehicle);
    let ok = true;
    if (isMatrices(run)) {
      memberSel.wrap.hidden = true;
      pointerField.wrap.hidden = false;
      const have = state.pointers?.length && state.pointers.every((p) => resolve(run.body, p) !== undefined);
      if (state.pointers && !have && state.shown) {
        notes.push(`Vehicle ${state.vehicle} has no number at ${state.pointers.join(', ')}: the study varies its tyre stiffness instead.`);
      }
      pointerField.input.value = (have ? state.pointers : ['/vehicle/contact_stiffness/0/0']).join(' ');
    } else {
      memberSel.wrap.hidden = false;
      pointerField.wrap.hidden = true;
      const members = membersOf(run.body.vehicle);
      // Grouped (the body, the axles together, each axle) when there are groups.
      const option = (m) => h('option', { value: m.key }, `${m.label} (${m.unit})`);
      const groups = [...new Set(members.map((m) => m.group))];
      memberSel.input.replaceChildren(...(groups.length > 1
        ? groups.map((g) => h('optgroup', { label: g }, members.filter((m) => m.group === g).map(option)))
        : members.map(option)));
      const want = state.pointers?.join(' ');
      const pick = (k) => members.find((m) => m.key === k);
      // A member lost matters only to a study shown: otherwise the form
      // simply offers this vehicle's default.
      if (want && !pick(want) && state.shown) {
        const what = state.label ? `"${state.label.toLowerCase()}"` : `number at ${state.pointers.join(', ')}`;
        notes.push(`Vehicle ${state.vehicle} (${MODELS[run.body.vehicle.model] ?? run.body.vehicle.model} now) has no ${what} any more: pick the member to vary.`);
        ok = false;
      }
      const m = (want && pick(want)) || pick('/vehicle/suspension_stiffness') ||
        members.find((x) => x.pointers.length > 1) || members[0];
      memberSel.input.value = m.key;
    }
    if (!ok || !(state.typed || (keep && state.shown && !fellBack))) defaultRange();
    else {
      from.input.value = state.from;
      to.input.value = state.to;
    }
    points.input.value = state.points;
    scale.input.value = state.scale;
    setUnits(chosenMember()?.unit);
    note.textContent = notes.join(' ');
    // The defaults just filled in are the form's state (unless the member
    // is lost: its pointers stay, to be said again).
    if (ok) readForm();
    return ok;
  }

  function readForm() {
    const m = chosenMember();
    state = {
      ...state, vehicle: vehicleSel.input.value, pointers: m?.pointers ?? null, label: m?.label ?? state.label,
      from: from.input.value, to: to.input.value, points: points.input.value, scale: scale.input.value,
    };
  }

  vehicleSel.input.addEventListener('change', () => {
    readForm();
    refreshForm(false);
  });
  memberSel.input.addEventListener('change', () => {
    setUnits(chosenMember()?.unit);
    if (!state.typed) defaultRange();
  });
  pointerField.input.addEventListener('change', () => {
    if (!state.typed) defaultRange();
  });
  for (const f of [from, to]) f.input.addEventListener('input', () => { state.typed = true; });

  // The error slots this panel owns, and the problem box's paragraphs it added.
  const slots = [vehicleSel, memberSel, pointerField, from, to, points, scale, { input: null, error: formError }];
  function clearErrors() {
    for (const s of slots) {
      s.error.textContent = '';
      s.input?.removeAttribute('aria-invalid');
    }
    hint.textContent = '';
    const box = document.getElementById('problem');
    if (box) {
      for (const el of box.querySelectorAll('[data-from="study"]')) el.remove();
      if (!box.children.length) box.hidden = true;
    }
  }

  function setBusy(s) {
    root.dataset.state = s;
    if (s !== 'busy') root.dataset.generation = String(gen);
  }

  async function run() {
    asked = true;
    readForm();
    clearErrors();
    const r = runOf(state.vehicle);
    const member = chosenMember();
    const my = ++gen;
    if (!r || !member || !member.pointers.length) {
      formError.textContent = r ? 'Pick the member to vary.' : 'Compute the scenario first.';
      setBusy('error');
      return;
    }
    const body = {
      vehicle: r.body.vehicle, irregularity: r.body.irregularity, speed: r.body.speed,
      ...(r.body.frequency_tolerance !== undefined ? { frequency_tolerance: r.body.frequency_tolerance } : {}),
      study: {
        pointers: member.pointers,
        ...Object.fromEntries([['min', from], ['max', to], ['points', points]]
          .map(([k, f]) => [k, numberOf(f.input.value)]).filter(([, v]) => v !== undefined)),
        scale: scale.input.value,
      },
    };
    const map = new FieldMap();
    map.add('', { input: null, error: formError });
    map.add('/vehicle', { input: vehicleSel.input, error: vehicleSel.error });
    // A value that makes the vehicle invalid is refused at the member itself.
    for (const p of member.pointers) map.add(p, from);
    const memberSlot = isMatrices(r) ? pointerField : memberSel;
    map.add('/study', { input: from.input, error: formError });
    map.add('/study/pointers', memberSlot);
    map.add('/study/min', from);
    map.add('/study/max', to);
    map.add('/study/points', points);
    map.add('/study/scale', scale);
    setBusy('busy');
    status.textContent = `Studying vehicle ${r.name}...`;
    const t0 = performance.now();
    runButton.disabled = true;
    let res;
    try {
      res = await study(body);
    } catch (e) {
      if (my !== gen) return;
      runButton.disabled = false;
      if (!(e instanceof ApiError)) throw e;
      status.textContent = 'The server refused the study: see the message by the fields.';
      showProblem(e, map, r);
      state.shown = false;
      ctx.share.update();
      setBusy('error');
      return;
    } finally {
      if (my === gen) runButton.disabled = false;
    }
    if (my !== gen) return;
    last = { body, res, run: r, member };
    state.shown = true;
    status.textContent = `Vehicle ${r.name} studied at ${res.values.length} values in ${Math.round(performance.now() - t0)} ms.`;
    draw();
    ctx.share.update();
    setBusy('done');
  }

  // The API's problem by this panel's fields (and the page's problem box),
  // with a plain word on a damped vehicle.
  function showProblem(e, map, r) {
    const box = document.getElementById('problem');
    const before = box ? new Set(box.childNodes) : new Set();
    ctx.showProblem(`Study of vehicle ${r.name}`, e.problem, map, e.status);
    if (box) {
      for (const node of [...box.childNodes]) {
        if (before.has(node)) continue;
        // main.js's showProblem appends a null (no list) as the text "null".
        if (node.nodeType === Node.TEXT_NODE) node.remove();
        else node.dataset.from = 'study';
      }
    }
    const atVehicle = (e.problem?.errors ?? []).some((i) => i.pointer === '/vehicle');
    const damped = Object.keys(r.body.vehicle).some((k) => /damping/.test(k)) ||
      (r.body.vehicle.axles ?? []).some((a) => Object.keys(a).some((k) => /damping/.test(k)));
    if (atVehicle && damped) {
      hint.textContent = `A study takes a vehicle without dampers: clear the damping fields of vehicle ${r.name} in the scenario and compute it again.`;
    }
    clearPlots(out);
    out.replaceChildren();
  }

  root.addEventListener('submit', (ev) => {
    ev.preventDefault();
    run();
  });

  fig12.addEventListener('click', () => {
    clearErrors();
    state = { ...FIG12.study, shown: true };
    // The 'computed' that follows runs the study (state.shown).
    ctx.loadScenario(structuredClone(FIG12.scenario));
  });

  // The form is read into state at every change, while ctx.last is still
  // the scenario it was built from (a new one may lack its member).
  form.addEventListener('input', () => readForm());
  form.addEventListener('change', () => readForm());

  ctx.on('computed', () => {
    const ok = refreshForm();
    if ((state.shown || asked) && ok) run();
    else if (!ok) {
      clearPlots(out);
      out.replaceChildren();
    }
  });
  // The speed in the summary follows the page's unit.
  units.onChange(() => {
    if (last && out.childElementCount) draw();
  });
  ctx.on('tab', (name) => {
    if (name === 'study' && !ctx.last) refreshForm();
  });

  ctx.share.register('study', {
    get() {
      const { vehicle, pointers, label, from: a, to: b, points: n, scale: s, typed, shown } = state;
      return pointers ? { vehicle, pointers, label, from: a, to: b, points: n, scale: s, typed, shown } : undefined;
    },
    set(s) {
      if (!s || typeof s !== 'object') return;
      state = {
        vehicle: String(s.vehicle ?? 'A'), pointers: Array.isArray(s.pointers) ? s.pointers.map(String) : null,
        label: typeof s.label === 'string' ? s.label : undefined,
        from: String(s.from ?? ''), to: String(s.to ?? ''), points: String(s.points ?? '7'),
        // The link's range is the one that was shown: it stays.
        scale: s.scale === 'log' ? 'log' : 'linear', typed: true, shown: !!s.shown,
      };
        if (ctx.last) refreshForm();
    },
  });
  // ---- the answer -----------------------------------------------------------

  function draw() {
    const { body, res, run: r, member } = last;
    clearPlots(out);
    out.replaceChildren();
    const n = res.frequencies_hz[0]?.length ?? 0;
    const m = res.contacts;
    const x = res.values;
    const xLabel = `${member.label} (${member.unit})`;
    // The scenario's own answer names the modes at the member's present value.
    let names = [];
    try {
      if (r.res?.modes?.length === n) names = modeNames(r.body.vehicle, r.res);
    } catch {
      names = [];
    }
    const modeLabel = (j) => (names[j] && names[j] !== `mode ${j + 1}` ? `mode ${j + 1} (${names[j]})` : `mode ${j + 1}`);
    // Each fleet vehicle that has the member: its value, marked.
    const marks = [];
    for (const v of ctx.last?.runs ?? []) {
      const vals = member.pointers.map((p) => resolve(v.body, p));
      if (vals.some((a) => a === undefined)) continue;
      const tag = TAGS[presetOf(v.body.vehicle)];
      const label = tag ? `${v.name} ${tag}` : v.name;
      const long = `vehicle ${v.name}${tag ? ` (${tag})` : ''}`;
      const same = marks.find((k) => k.x === vals[0]);
      if (same) {
        same.label += `, ${label}`;
        same.long += ` and ${long}`;
      } else marks.push({ x: vals[0], label, long });
    }
    const logX = body.study.scale === 'log';
    const grouped = res.groups.some((g) => g.some((first, j) => first !== j));
    const speed = `${fmt(units.show(res.speed))} ${units.speed}`;

    const base = member.pointers.map((p) => resolve(r.body, p));
    const head = h('p', { class: 'study-head', dataset: { test: 'study-summary' } },
      `Vehicle ${r.name}: ${member.label.toLowerCase()} from ${num(x[0])} to ${num(x.at(-1))} ${member.unit}, ${x.length} values` +
      `${member.pointers.length > 1 ? ` (the ${member.pointers.length} members take the same value)` : ''}, at ${speed}. ` +
      (new Set(base).size > 1 ? `In the scenario they differ (${base.map((b) => num(b)).join(', ')} ${member.unit}); the marks show the first. ` : '') +
      (marks.length ? `The dashed lines mark the present value${marks.length > 1 ? 's' : ''}: ${marks.map((k) => `${k.long} ${num(k.x)} ${member.unit}`).join(', ')}.` : ''));
    out.append(head);

    const plots = h('div', { class: 'plots study-plots' });
    out.append(plots);
    plot(plots, {
      name: 'study-freq',
      note: names.length ? `Mode j is the j-th lowest at each value; the names are those at vehicle ${r.name}'s present value.` : 'Mode j is the j-th lowest at each value.',
      title: `Natural frequencies against the ${member.label.toLowerCase()}`,
      xLabel, yLabel: 'Frequency (Hz)', x,
      curves: Array.from({ length: n }, (_, j) => ({ label: modeLabel(j), y: res.frequencies_hz.map((f) => f[j]) })),
      logX, vlines: marks,
    });
    for (let p = 0; p < m; p++) {
      plot(plots, {
        name: `study-c${p + 1}-loads`,
        title: `Contact ${p + 1}: load amplitude of each mode, its peak bound and rms`,
        note: grouped ? 'Modes of one repeated frequency are reported together: the group\'s load in its first mode, 0 in the others.' : undefined,
        xLabel, yLabel: 'Dynamic load (N)', x,
        curves: [
          ...Array.from({ length: n }, (_, j) => ({ label: modeLabel(j), y: res.mode_coefficients.map((c) => c[j][p]) })),
          { label: 'peak bound', y: res.peak_bound.map((b) => b[p]), color: 6, dash: true },
          { label: 'rms', y: res.rms.map((b) => b[p]), color: 7, dash: [2, 3] },
        ],
        logX, vlines: marks,
      });
    }
    const halved = halvedSentence(res, r, member, names);
    if (halved) out.append(halved);
    out.append(...table(res, member, n, m));
    out.append(h('div', { class: 'actions' }, csvButton('Download the table as CSV', 'potholed-study.csv',
      () => study(body, { accept: 'text/csv' }),
      (e) => (e instanceof ApiError ? ctx.showProblem('Study CSV', e.problem, new FieldMap(), e.status) : ctx.setStatus(String(e))))));
  }

  // The paper's point of Fig. 12: halving the member (the suspension's
  // stiffness, steel to air) raises the axle-hop load by about 15 %.  Said
  // when the values hold the vehicle's own value and its half.
  function halvedSentence(res, r, member, names) {
    if (r.body.vehicle.model !== 'quarter_car' || res.contacts !== 1) return null;
    const v0 = resolve(r.body, member.pointers[0]);
    const find = (v) => res.values.findIndex((x) => Math.abs(x - v) <= 1e-12 * Math.abs(v));
    const i0 = find(v0);
    const i1 = find(v0 / 2);
    if (v0 === undefined || i0 < 0 || i1 < 0) return null;
    const n = res.frequencies_hz[0].length;
    const c = (i, j) => res.mode_coefficients[i][j][0];
    const kN = (v) => `${fmt(v / 1000, 3)} kN`;
    const pct = (a, b) => {
      const d = (b / a - 1) * 100;
      return `${d >= 0 ? '+' : '−'}${Math.abs(d).toFixed(1)} %`;
    };
    const hi = n - 1;
    const nm = (j) => (names[j] ? `${names[j]} (mode ${j + 1})` : `mode ${j + 1}`);
    const paper = member.pointers[0] === '/vehicle/suspension_stiffness' ? ': the paper\'s "about 15 %" for an air suspension' : '';
    return h('p', { class: 'study-halved', dataset: { test: 'study-halved', ratio: String(c(i1, hi) / c(i0, hi)) } },
      `Halving the ${member.label.toLowerCase()} from ${num(v0)} to ${num(v0 / 2)} ${member.unit} changes the load of the ` +
      `${nm(hi)} from ${kN(c(i0, hi))} to ${kN(c(i1, hi))} (${pct(c(i0, hi), c(i1, hi))})` +
      (n > 1 ? ` and that of the ${nm(0)} from ${kN(c(i0, 0))} to ${kN(c(i1, 0))} (${pct(c(i0, 0), c(i1, 0))})` : '') + `${paper}.`);
  }

  function table(res, member, n, m) {
    const ths = [
      h('th', { scope: 'col' }, `${member.label} (${member.unit})`),
      ...Array.from({ length: n }, (_, j) => h('th', { scope: 'col' }, `Mode ${j + 1} (Hz)`)),
      ...Array.from({ length: m }, (_, p) => h('th', { scope: 'col' }, `Peak bound, contact ${p + 1} (N)`)),
      ...Array.from({ length: m }, (_, p) => h('th', { scope: 'col' }, `RMS, contact ${p + 1} (N)`)),
      h('th', { scope: 'col' }, 'Warnings'),
    ];
    const rows = res.values.map((v, k) => {
      const ws = res.warnings[k] ?? [];
      return h('tr', {},
        h('th', { scope: 'row' }, num(v)),
        res.frequencies_hz[k].map((f) => h('td', {}, fmt(f))),
        res.peak_bound[k].map((b) => h('td', {}, fmt(b))),
        res.rms[k].map((b) => h('td', {}, fmt(b))),
        h('td', { class: ws.length ? 'warnings' : '' }, ws.length
          ? h('details', {}, h('summary', {}, `${ws.length} warning${ws.length > 1 ? 's' : ''}`),
            h('ul', {}, ws.map((w) => h('li', {}, w.message ?? w.code))))
          : 'none'));
    });
    // The title outside the scroll box, so that it wraps at the box's width.
    const id = newId('study-table');
    return [
      h('p', { class: 'study-table-title', id }, 'Each value: natural frequencies; peak bound and rms of each contact\'s dynamic load'),
      h('div', { class: 'scroll study-table' },
        h('table', { class: 'data', dataset: { table: 'study' }, 'aria-labelledby': id },
          h('thead', {}, h('tr', {}, ths)), h('tbody', {}, rows))),
    ];
  }

  refreshForm();
}
