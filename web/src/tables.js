// tables: the modes, the harmonics and the bounds of one response.

import { h, fmt } from './dom.js';

function table(caption, head, rows, name) {
  return h('table', { class: 'data', dataset: { table: name } },
    h('caption', {}, caption),
    h('thead', {}, h('tr', {}, head.map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, rows.map((r) => h('tr', {}, r.map((c, i) => (i === 0 ? h('th', { scope: 'row' }, c) : h('td', {}, c)))))));
}

const list = (a) => (Array.isArray(a) ? a.map((v) => fmt(v)).join(', ') : fmt(a));

export function modesTable(name, res) {
  const damped = res.modes.some((m) => 'eigenvalue' in m);
  const head = ['Mode', 'Frequency (Hz)', 'Modal mass (kg)', 'Modal stiffness (N/m)',
    'Scaling a_jp, per contact', 'Shape (unit norm)', ...(damped ? ['Eigenvalue (re, im; 1/s)'] : [])];
  const rows = res.modes.map((m, j) => [String(j), fmt(m.frequency_hz), fmt(m.modal_mass),
    fmt(m.modal_stiffness), list(m.scaling), list(m.shape), ...(damped ? [list(m.eigenvalue)] : [])]);
  return table(`Vehicle ${name}: modes`, head, rows, `modes-${name}`);
}

export function harmonicsTable(name, res) {
  const damped = res.harmonics.some((x) => 'decay_rate' in x);
  const head = ['Harmonic', 'Frequency (Hz)', 'Modes', 'gamma = f b / v', 'Phi(gamma)'];
  if (damped) head.push('Decay rate (1/s)', 'Damping ratio');
  for (let p = 0; p < res.contacts; p++) {
    head.push(`alpha, contact ${p + 1} (N)`, `Coefficient, contact ${p + 1} (N)`,
      `Phase, contact ${p + 1} (rad)`, `Envelope, contact ${p + 1} (N)`);
  }
  const rows = res.harmonics.map((x, k) => {
    const r = [`h${k + 1}`, fmt(x.frequency_hz), (x.modes ?? []).join(', '), fmt(x.gamma), fmt(x.phi)];
    if (damped) r.push(fmt(x.decay_rate), fmt(x.damping_ratio));
    for (let p = 0; p < res.contacts; p++) {
      r.push(fmt(x.alpha?.[p] ?? null), fmt(x.coefficients?.[p]), fmt(x.phase?.[p]), fmt(x.envelope?.[p] ?? null));
    }
    return r;
  });
  return table(`Vehicle ${name}: harmonics after t_free = ${fmt(res.reference_time)} s`, head, rows, `harmonics-${name}`);
}

export function summary(name, res) {
  const items = [
    ['vehicle_id', res.vehicle_id],
    ['Degrees of freedom, contacts', `${res.dofs}, ${res.contacts}`],
    ['Contact positions l (m)', list(res.contact_positions)],
    ['Statically determinate (Lemma 1 residual)', `${res.statically_determinate ? 'yes' : 'no'} (${fmt(res.lemma_residual, 3)})`],
    ['Static contact forces (N)', res.static_contact_forces ? list(res.static_contact_forces) : 'no gravity DOFs given'],
    ['Peak bound, sum of C (N)', list(res.peak_bound)],
    ['RMS (N)', list(res.rms)],
  ];
  if (res.nonproportionality !== undefined) items.push(['Non-proportionality of the damping', fmt(res.nonproportionality)]);
  return h('div', { class: 'summary' },
    h('dl', {}, items.map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)])),
    res.warnings?.length ? h('ul', { class: 'warnings' }, res.warnings.map((w) => h('li', {}, w.message))) : null);
}
