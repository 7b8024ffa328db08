// modes: a name for each mode of a vehicle, by what moves most.  A mode's
// kinetic energy is split among the parts of the vehicle (the body's
// bounce and pitch, each axle's hop; for a tractor with semitrailer, each
// body's bounce and pitch), the part with the largest share names the
// mode, and a second part with at least half as much joins the name.  The
// shares use the mode's shape (in the DOFs of docs/model.md) and the
// masses of the request's vehicle.

// [[part name, share, heave]] of shape s for vehicle v (heave: the part's
// signed vertical motion, null for a pitch), or null when the model's
// masses are not known here.
function parts(v, s) {
  const sq = (x) => x * x;
  const axles = (first) => (v.axles ?? []).map((a, i) => [`axle ${i + 1}`, (a.unsprung_mass ?? 0) * sq(s[first + i] ?? 0), s[first + i] ?? 0]);
  if (v.model === 'quarter_car') {
    return [['body bounce', v.sprung_mass * sq(s[0]), s[0]], ['axle 1', v.unsprung_mass * sq(s[1]), s[1]]];
  }
  if (v.model === 'rigid_body') {
    return [['body bounce', v.mass * sq(s[0]), s[0]], ['body pitch', v.pitch_inertia * sq(s[1]), null], ...axles(2)];
  }
  if (v.model === 'articulated' && v.tractor && v.trailer && v.kingpin) {
    const z2 = s[0] + v.kingpin.tractor_position * s[1] - v.kingpin.trailer_position * s[2];
    return [['tractor bounce', v.tractor.mass * sq(s[0]), s[0]], ['tractor pitch', v.tractor.pitch_inertia * sq(s[1]), null],
      ['trailer bounce', v.trailer.mass * sq(z2), z2], ['trailer pitch', v.trailer.pitch_inertia * sq(s[2]), null], ...axles(3)];
  }
  if (v.model === 'matrices' && Array.isArray(v.mass)) {
    return s.map((x, i) => [`DOF ${i + 1}`, (v.mass[i]?.[i] ?? 0) * sq(x), null]);
  }
  return null;
}

// ", in phase" or ", opposed" for parts that both move up and down.
function phase(list) {
  const hv = list.map((q) => q[2]);
  if (hv.length < 2 || hv.some((x) => x === null || x === 0)) return '';
  return hv.every((x) => Math.sign(x) === Math.sign(hv[0])) ? ', in phase' : ', opposed';
}

// "axle hop, axles 2 and 3" from ["axle 2", "axle 3"].
function axleName(list, v) {
  // A quarter car has one axle: its hop needs no number.
  if (v.model === 'quarter_car') return 'axle hop';
  const n = list.map((a) => a.slice(5));
  return n.length === 1 ? `axle hop, axle ${n[0]}` : `axle hop, axles ${n.slice(0, -1).join(', ')} and ${n.at(-1)}`;
}

// The name of each mode of res (a /coefficients answer) of vehicle v.
export function modeNames(v, res) {
  return res.modes.map((m, j) => {
    const s = m.shape;
    const p = Array.isArray(s) && s.every((x) => typeof x === 'number') ? parts(v, s) : null;
    if (!p) return `mode ${j + 1}`;
    const total = p.reduce((a, [, e]) => a + e, 0);
    if (!(total > 0)) return `mode ${j + 1}`;
    const sorted = p.slice().sort((a, b) => b[1] - a[1]);
    const top = sorted[0];
    // Axles moving together (a tandem's hop in or out of phase) are named together.
    if (top[0].startsWith('axle ')) {
      const together = sorted.filter(([k, e]) => k.startsWith('axle ') && e >= 0.5 * top[1])
        .sort((a, b) => Number(a[0].slice(5)) - Number(b[0].slice(5)));
      const rest = sorted.find(([k, e]) => !k.startsWith('axle ') && e >= 0.5 * top[1]);
      const name = `${axleName(together.map(([k]) => k), v)}${together.length > 1 ? phase(together) : ''}`;
      return rest ? `${name}, with ${rest[0]}` : name;
    }
    const second = sorted[1];
    if (second && second[1] >= 0.5 * top[1]) {
      const hop = v.model === 'quarter_car' ? 'axle hop' : `hop of ${second[0]}`;
      return `${top[0]} with ${second[0].startsWith('axle ') ? hop : second[0]}${phase([top, second])}`;
    }
    return top[0];
  });
}
