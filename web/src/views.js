// views: the result panels of the scenario: the overview (per vehicle, the
// loads per contact, the modes by name and the harmonics), the tyre loads
// in time (static, dynamic and total, lift-off shaded, the peak bound as a
// band), the spectrum (harmonic amplitudes against frequency, the bridge's
// frequencies marked) and the curves of the paper's Figs. 6 to 11 (Phi_j
// once, then per contact).  Every number drawn or written is the API's;
// the only arithmetic here is a unit (km/h, a width b = (b/v) v) and the
// total load, static + dynamic.

import { h, fmt, newId } from './dom.js';
import { plot, clearPlots, DASHES } from './plots.js';
import { units } from './units.js';
import { modeNames } from './modes.js';
import { call, coefficients } from './api.js';
import { csvButton, tableButton } from './export.js';
import { ctx } from './context.js';

// What the reader chose for the views: the width axis of the b/v curves
// ('b', the width in m at the scenario's speed, or 'bv', b/v in s).
export const viewOptions = { state: { width: 'b' }, onChange: () => {} };

const PANELS = ['panel-overview', 'panel-loads', 'panel-spectrum', 'panel-curves'];

export function clearViews() {
  for (const id of PANELS) {
    const el = document.getElementById(id);
    clearPlots(el);
    el.replaceChildren(h('p', { class: 'note' }, 'Nothing to show: the scenario has not been computed.'));
  }
}

const dashOf = (i) => DASHES[i % DASHES.length];
const list = (a) => (Array.isArray(a) ? a.map((v) => fmt(v)).join(', ') : fmt(a));

function table(caption, head, rows, name, { csv = true } = {}) {
  const t = h('table', { class: 'data', dataset: { table: name } },
    h('caption', {}, caption),
    h('thead', {}, h('tr', {}, head.map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, rows.map((r) => h('tr', { class: r.cls ?? null }, r.map((c, i) => (i === 0 ? h('th', { scope: 'row' }, c) : h('td', {}, c)))))));
  const box = h('div', { class: 'table-box' }, h('div', { class: 'scroll' }, t));
  if (csv) {
    box.append(h('div', { class: 'table-actions' }, tableButton(t)));
  }
  return box;
}

// The vehicle's label for people: "A" alone, or "A (quarter car ...)".
function vehicleTitle(run) {
  const v = run.body.vehicle;
  const what = {
    quarter_car: 'quarter car', rigid_body: `rigid body on ${v.axles?.length ?? 0} axles`,
    articulated: `tractor and semitrailer on ${v.axles?.length ?? 0} axles`, matrices: 'matrices',
  }[v.model] ?? v.model;
  return `Vehicle ${run.name} (${what})`;
}

// ---- the overview ------------------------------------------------------------

function warningsList(warnings) {
  if (!warnings?.length) return null;
  return h('ul', { class: 'warnings' }, warnings.map((w) => h('li', { dataset: { code: w.code ?? '' } }, w.message ?? String(w))));
}

export function drawOverview(root, runs) {
  clearPlots(root);
  root.replaceChildren();
  for (const run of runs) {
    const { res, name } = run;
    const names = modeNames(run.body.vehicle, res);
    run.modeNames = names;
    const damped = res.harmonics.some((x) => 'decay_rate' in x);
    const contacts = [];
    for (let p = 0; p < res.contacts; p++) {
      const st = res.static_contact_forces?.[p] ?? null;
      const pb = res.peak_bound[p];
      contacts.push(Object.assign([`Contact ${p + 1}`, fmt(res.contact_positions[p]), fmt(st), fmt(pb), fmt(res.rms[p]),
        st === null ? '--' : fmt(st - pb)], { cls: st !== null && st - pb < 0 ? 'lift-off' : null }));
    }
    const modeRows = res.modes.map((m, j) => [`${j + 1}`, names[j], fmt(m.frequency_hz), fmt(m.modal_mass), fmt(m.modal_stiffness),
      list(m.scaling), list(m.shape), ...('eigenvalue' in m ? [list(m.eigenvalue)] : [])]);
    const modeHead = ['Mode', 'What moves most', 'Frequency (Hz)', 'Modal mass (kg)', 'Modal stiffness (N/m)', 'Scaling a_jp, per contact', 'Shape (unit norm)',
      ...(res.modes.some((m) => 'eigenvalue' in m) ? ['Eigenvalue (re, im; 1/s)'] : [])];
    const harmHead = ['Harmonic', 'Frequency (Hz)', 'Modes', 'gamma = f b / v', 'Phi(gamma)', ...(damped ? ['Decay rate (1/s)', 'Damping ratio'] : [])];
    const harmRows = res.harmonics.map((x, k) => [`${k + 1}`, fmt(x.frequency_hz),
      (x.modes ?? []).map((j) => `${j + 1} (${names[j]})`).join(', '), fmt(x.gamma), fmt(x.phi),
      ...(damped ? [fmt(x.decay_rate), fmt(x.damping_ratio)] : [])]);
    // One row a harmonic and contact: a truck's five contacts stay narrow.
    const coefRows = [];
    res.harmonics.forEach((x, k) => {
      for (let p = 0; p < res.contacts; p++) {
        coefRows.push([`${k + 1}`, `${p + 1}`, fmt(x.alpha?.[p] ?? null), fmt(x.coefficients?.[p]), fmt(x.phase?.[p]), fmt(x.envelope?.[p] ?? null)]);
      }
    });
    const facts = h('dl', { class: 'facts' },
      h('dt', {}, 'Degrees of freedom, contacts'), h('dd', {}, `${res.dofs}, ${res.contacts}`),
      h('dt', {}, 'End of the passage t_free'), h('dd', {}, `${fmt(res.reference_time)} s`),
      h('dt', {}, 'Statically determinate (Lemma 1)'), h('dd', {}, `${res.statically_determinate ? 'yes' : 'no'} (residual ${fmt(res.lemma_residual, 3)})`),
      res.nonproportionality !== undefined ? [h('dt', {}, 'Non-proportionality of the damping'), h('dd', {}, fmt(res.nonproportionality))] : null,
      h('dt', {}, 'Vehicle id'), h('dd', { class: 'id' }, res.vehicle_id));
    const apiCsv = csvButton('All curves (CSV)', `potholed-vehicle-${name}.csv`,
      () => coefficients(run.body, { accept: 'text/csv' }), (e) => ctx.showProblem(`CSV of vehicle ${name}`, e.problem, run.map, e.status));
    root.append(h('section', { class: 'vehicle-results', dataset: { vehicle: name } },
      h('h3', {}, vehicleTitle(run)),
      warningsList(res.warnings),
      table(`Vehicle ${name}: loads per contact after the passage (compression positive)`,
        ['Contact', 'Position l (m)', 'Static load (N)', 'Peak bound of the dynamic load (N)', 'RMS (N)', 'Static less peak bound (N)'], contacts, `contacts-${name}`),
      table(`Vehicle ${name}: modes`, modeHead, modeRows, `modes-${name}`),
      table(`Vehicle ${name}: harmonics after t_free = ${fmt(res.reference_time)} s`, harmHead, harmRows, `harmonics-${name}`),
      table(`Vehicle ${name}: Fourier coefficient of each harmonic at each contact`,
        ['Harmonic', 'Contact', 'alpha (N)', 'Coefficient C (N)', 'Phase (rad)', 'Envelope (N)'], coefRows, `coefficients-${name}`),
      h('details', { class: 'more' }, h('summary', {}, 'More about this vehicle'), facts),
      h('p', { class: 'actions' }, apiCsv, h('span', { class: 'help' }, ' the server\'s table of every curve of this vehicle')),
    ));
  }
}

// ---- the loads in time -------------------------------------------------------

// The static load of contact p: the /simulate answer's, else the
// /coefficients answer's (the same vehicle), else null (a `matrices`
// vehicle without gravity DOFs).
function staticLoad(run, p) {
  return run.sim?.static_contact_forces?.[p] ?? run.res?.static_contact_forces?.[p] ?? null;
}

// The dynamic and total loads of contact p, sample by sample.
function loadsOf(run, p) {
  const st = staticLoad(run, p);
  const raw = run.sim.contact_forces[p];
  if (run.sim.loads === 'total') return { st, total: raw.slice(), dyn: st === null ? null : raw.map((f) => f - st) };
  return { st, dyn: raw.slice(), total: st === null ? null : raw.map((f) => st + f) };
}

export function drawLoads(root, runs, offered) {
  clearPlots(root);
  root.replaceChildren();
  const sims = runs.filter((r) => r.sim);
  if (!sims.length) {
    root.append(h('p', { class: 'note' }, offered ? 'No loads in time were computed.'
      : 'Tick "Compute the tyre loads in time" in the scenario to see the loads against time.'));
    return;
  }
  const rows = [];
  for (const r of sims) {
    r.sim.peak_force.forEach((f, p) => {
      const { total } = loadsOf(r, p);
      const least = r.sim.min_total_load?.[p] ?? (total ? Math.min(...total) : null);
      rows.push(Object.assign([`${r.name}, contact ${p + 1}`, fmt(staticLoad(r, p)), fmt(f), fmt(r.sim.peak_time[p]), fmt(least),
        fmt(r.res.peak_bound[p]), fmt(r.sim.dynamic_load_coefficient?.[p] ?? null)], { cls: least !== null && least < 0 ? 'lift-off' : null }));
    });
  }
  root.append(h('p', { class: 'help' }, 'Tyre loads on the road, compression positive: static, dynamic and their total. ',
    'Shaded red: the total is below zero, so the tyre would leave the road (the linear model stops holding there). ',
    'Band: static load plus or minus the peak bound, which the load never leaves after the passage (t >= t_free).'));
  root.append(table('Tyre loads over the history', ['Vehicle, contact', 'Static load (N)', 'Largest |dynamic load| (N)', 'At t (s)', 'Least total load (N)',
    'Peak bound (N)', 'Dynamic load coefficient'], rows, 'peaks'));
  const csvs = h('p', { class: 'actions' }, 'The server\'s history, CSV: ', sims.map((r) => csvButton(`vehicle ${r.name}`, `potholed-history-${r.name}.csv`,
    () => call('/simulate', r.simBody, { accept: 'text/csv' }), (e) => ctx.showProblem(`History CSV of vehicle ${r.name}`, e.problem, r.map, e.status))));
  root.append(csvs);
  const grid = h('div', { class: 'plots' });
  root.append(grid);
  const m = Math.max(...sims.map((r) => r.sim.contact_forces.length));
  for (let p = 0; p < m; p++) {
    const here = sims.filter((r) => p < r.sim.contact_forces.length);
    const time = here[0].sim.time;
    const curves = [];
    const shade = [];
    here.forEach((r) => {
      const k = runs.indexOf(r);
      const { st, dyn, total } = loadsOf(r, p);
      if (total) {
        shade.push(curves.length);
        curves.push({ label: `${r.name} total`, y: total, color: k, dash: dashOf(k) });
        curves.push({ label: `${r.name} static`, y: total.map(() => st), color: 7, dash: [2, 4] });
      }
      curves.push({ label: `${r.name} dynamic`, y: dyn, color: k, dash: dashOf(k), thin: true });
      if (st !== null) {
        const t0 = r.res.reference_time;
        const pb = r.res.peak_bound[p];
        curves.push({ label: `${r.name} static + peak bound`, y: time.map((t) => (t >= t0 ? st + pb : null)), band: 'hi' });
        curves.push({ label: `${r.name} static - peak bound`, y: time.map((t) => (t >= t0 ? st - pb : null)), band: 'lo' });
      }
    });
    plot(grid, {
      name: `c${p + 1}-loads`,
      title: `Tyre load at contact ${p + 1} against time`,
      xLabel: 't (s)', yLabel: 'load (N)', x: time, curves, markerX: null, shade,
      vlines: here.length === 1 ? [{ x: here[0].res.reference_time, label: 't_free' }] : [],
    });
  }
}

// ---- the spectrum ----------------------------------------------------------------

// The bridge's frequencies to mark: those within the plot's range (up to
// 1.25 times the highest harmonic), the first always.
function bridgeMarks(bridge, fmax) {
  const f = bridge?.bridge?.frequencies_hz ?? [];
  return f.map((x, n) => ({ x, label: `bridge ${n + 1}` })).filter((m, n) => n === 0 || m.x <= 1.25 * fmax);
}

export function drawSpectrum(root, runs, bridge) {
  clearPlots(root);
  root.replaceChildren();
  const fmax = Math.max(...runs.flatMap((r) => r.res.harmonics.map((x) => x.frequency_hz)));
  const marks = bridgeMarks(bridge, fmax);
  const damped = runs.some((r) => r.res.harmonics.some((x) => 'decay_rate' in x));
  root.append(h('p', { class: 'help' }, 'Amplitude of each harmonic of the dynamic tyre load after the passage, against its frequency',
    damped ? ' (a damped harmonic\'s amplitude at t_free; it then decays at its decay rate)' : '', '. ',
    bridge ? `Dashed: the bridge's natural frequencies (${bridge.bridge.frequencies_hz.map((f) => fmt(f, 4)).join(', ')} Hz).`
      : 'Compute a bridge in the Bridge tab to mark its natural frequencies here.'));
  const grid = h('div', { class: 'plots' });
  root.append(grid);
  const m = Math.max(...runs.map((r) => r.res.contacts));
  for (let p = 0; p < m; p++) {
    const here = runs.filter((r) => p < r.res.contacts);
    const xs = [...new Set([...here.flatMap((r) => r.res.harmonics.map((x) => x.frequency_hz)), ...marks.map((mk) => mk.x)])].sort((a, b) => a - b);
    const curves = here.map((r) => {
      const k = runs.indexOf(r);
      const y = xs.map(() => null);
      r.res.harmonics.forEach((x) => {
        y[xs.indexOf(x.frequency_hz)] = Math.abs(x.coefficients[p]);
      });
      return { label: `vehicle ${r.name}`, y, color: k };
    });
    plot(grid, {
      name: `c${p + 1}-spectrum`,
      title: `Spectrum of the tyre load at contact ${p + 1}`,
      xLabel: 'frequency (Hz)', yLabel: '|C| (N)', x: xs, curves, markerX: null, stems: true, fromZero: true, vlines: marks,
    });
  }
}

// ---- the curves (Figs. 6 to 11) --------------------------------------------------

function harmonicLabel(name, res, k) {
  return `${name} h${k + 1} ${fmt(res.harmonics[k].frequency_hz, 4)} Hz`;
}

// The curves of one quantity of every vehicle.
function curvesOf(runs, all, get, marker) {
  const out = [];
  for (const run of runs) {
    const vk = all.indexOf(run);
    run.res.harmonics.forEach((hm, k) => {
      const y = get(run.res, k);
      if (!y) return;
      out.push({ label: harmonicLabel(run.name, run.res, k), y, marker: marker(hm), color: k, dash: dashOf(vk), vehicle: run.name, harmonic: k });
    });
  }
  return out;
}

// The width-axis switch: b (m) or b/v (s).
function widthSwitch() {
  const name = newId('width');
  return h('fieldset', { class: 'inline' }, h('legend', {}, 'Width axis'), [['b', 'width b (m) at the scenario\'s speed'], ['bv', 'b/v (s)']].map(([val, text]) => {
    const id = newId('w');
    const r = h('input', { type: 'radio', name, id, value: val, checked: viewOptions.state.width === val });
    r.addEventListener('change', () => {
      if (!r.checked) return;
      viewOptions.state.width = val;
      viewOptions.onChange();
    });
    return h('span', { class: 'toggle' }, r, h('label', { for: id }, text));
  }));
}

export function drawCurves(root, runs) {
  clearPlots(root);
  root.replaceChildren();
  const req = runs[0].body;
  const speed = req.speed;
  const c = (r) => r.curves ?? {};
  const bvGrid = c(runs[0].res).b_over_v;
  const spGrid = c(runs[0].res).speed;
  const single = !Array.isArray(req.irregularity);
  const width = single ? (req.irregularity.width ?? (req.irregularity.x ? req.irregularity.x.at(-1) - req.irregularity.x[0] : null)) : null;
  const bv = width === null ? null : width / speed;
  const inB = viewOptions.state.width === 'b';
  // Against b/v at the scenario's speed, the width is b = (b/v) v.
  const wx = (a) => (inB ? a.map((x) => x * speed) : a.slice());
  const wMark = bv === null ? null : inB ? bv * speed : bv;
  const wLabel = inB ? 'b (m)' : 'b/v (s)';
  const notes = [];
  if (!bvGrid) notes.push('The curves against the width are drawn for a single irregularity only.');
  if (!spGrid) notes.push('No speed curves were asked for.');
  root.append(h('div', { class: 'curve-head' }, bvGrid ? widthSwitch() : null, notes.length ? h('p', { class: 'note' }, notes.join(' ')) : null));
  const grid = h('div', { class: 'plots' });
  root.append(grid);
  if (bvGrid) {
    const phi = curvesOf(runs, runs, (r, k) => c(r).phi?.[k], (hm) => hm.phi);
    if (phi.length) {
      plot(grid, {
        name: 'phi', title: `Phi_j against ${inB ? `the width at v = ${fmt(units.show(speed))} ${units.speed}` : 'b/v'} (the same at every contact)`,
        xLabel: wLabel, yLabel: 'Phi_j (1)', x: wx(bvGrid), curves: phi, markerX: wMark,
      });
    }
  }
  const m = Math.max(...runs.map((r) => r.res.contacts));
  for (let p = 0; p < m; p++) {
    const at = runs.filter((r) => p < r.res.contacts);
    const sec = h('section', { class: 'contact', dataset: { contact: p + 1 } },
      h('h3', {}, `Contact ${p + 1}`, m > 1 ? h('span', { class: 'note' }, ` (${at.map((r) => `${r.name}: l = ${fmt(r.res.contact_positions[p])} m`).join(', ')})`) : null));
    const g = h('div', { class: 'plots' });
    sec.append(g);
    root.append(sec);
    const tag = `c${p + 1}`;
    if (bvGrid) {
      plot(g, {
        name: `${tag}-coef-bv`, title: `Coefficients C_j against ${inB ? 'the width' : 'b/v'} at v = ${fmt(units.show(speed))} ${units.speed}, contact ${p + 1}`,
        xLabel: wLabel, yLabel: 'C_j (N)', x: wx(bvGrid), curves: curvesOf(at, runs, (r, k) => c(r).coefficients_vs_b_over_v?.[k]?.[p], (hm) => hm.coefficients[p]), markerX: wMark,
      });
    }
    if (spGrid) {
      const alpha = curvesOf(at, runs, (r, k) => c(r).alpha?.[k]?.[p], (hm) => hm.alpha?.[p] ?? null);
      if (alpha.length) {
        plot(g, {
          name: `${tag}-alpha`, title: `alpha_j against speed, contact ${p + 1}`,
          xLabel: units.label(), yLabel: 'alpha_j (N)', x: units.showAll(spGrid), curves: alpha, markerX: units.show(speed),
        });
      }
      plot(g, {
        name: `${tag}-coef-speed`, title: `Coefficients C_j against speed${width !== null ? ` at b = ${fmt(width)} m` : ''}, contact ${p + 1}`,
        xLabel: units.label(), yLabel: 'C_j (N)', x: units.showAll(spGrid), curves: curvesOf(at, runs, (r, k) => c(r).coefficients_vs_speed?.[k]?.[p], (hm) => hm.coefficients[p]), markerX: units.show(speed),
      });
    }
  }
}

