// presets: the paper's vehicles (tests/data/paper.json: the paper's published values),
// a 3-axle truck and VBI-2D's tractor with semitrailer, each with the passage it is
// shown with.

const HALF_CAR_AXLE = { unsprung_mass: 2000, suspension_stiffness: 4e6, tire_stiffness: 1.2e7 };

export const PRESETS = {
  'quarter-steel': {
    label: 'Quarter car, steel suspension (paper section 3.3, Fig. 4)',
    vehicle: {
      model: 'quarter_car', sprung_mass: 36000, unsprung_mass: 4000,
      suspension_stiffness: 8e6, tire_stiffness: 2.4e7,
    },
    road: [{ shape: 'cosine', depth: 0.01, width: 1.2, offset: 0 }],
    speed: 20,
    curves: { b_over_v: { min: 0.005, max: 0.6, points: 200 }, speed: { min: 2, max: 40, points: 200 } },
  },
  'quarter-air': {
    label: 'Quarter car, air suspension: k_s halved (paper section 4, Fig. 12)',
    vehicle: {
      model: 'quarter_car', sprung_mass: 36000, unsprung_mass: 4000,
      suspension_stiffness: 4e6, tire_stiffness: 2.4e7,
    },
    road: [{ shape: 'cosine', depth: 0.01, width: 1.2, offset: 0 }],
    speed: 20,
    curves: { b_over_v: { min: 0.005, max: 0.6, points: 200 }, speed: { min: 2, max: 40, points: 200 } },
  },
  'half-car': {
    label: 'Half car (paper section 3.5, Figs. 6 to 11)',
    vehicle: {
      model: 'rigid_body', mass: 36000, pitch_inertia: 144000,
      axles: [{ position: 1.5, ...HALF_CAR_AXLE }, { position: -1.5, ...HALF_CAR_AXLE }],
    },
    road: [{ shape: 'cosine', depth: 0.01, width: 1.0, offset: 0 }],
    speed: 10,
    curves: { b_over_v: { min: 0.005, max: 1.0, points: 200 }, speed: { min: 2, max: 40, points: 200 } },
  },
  'truck-3': {
    label: '3-axle rigid truck: a steer axle and a tandem',
    vehicle: {
      model: 'rigid_body', mass: 20000, pitch_inertia: 8e4,
      axles: [
        { position: 3.0, unsprung_mass: 700, suspension_stiffness: 6e5, tire_stiffness: 2e6 },
        { position: -1.0, unsprung_mass: 1100, suspension_stiffness: 1.5e6, tire_stiffness: 3.5e6 },
        { position: -2.3, unsprung_mass: 900, suspension_stiffness: 1.3e6, tire_stiffness: 4.5e6 },
      ],
    },
    road: [{ shape: 'cosine', depth: 0.01, width: 1.0, offset: 0 }],
    speed: 15,
    curves: { b_over_v: { min: 0.005, max: 1.0, points: 200 }, speed: { min: 2, max: 40, points: 200 } },
  },
  'tractor-semitrailer': {
    label: 'Tractor with semitrailer (5 axles): VBI-2D\'s truck (examples/tractor-semitrailer.json)',
    vehicle: {
      model: 'articulated',
      tractor: { mass: 4500, pitch_inertia: 4604 },
      trailer: { mass: 31450, pitch_inertia: 16302 },
      kingpin: { tractor_position: -2.15, trailer_position: 6.15 },
      axles: [
        { body: 'tractor', position: 0.5, unsprung_mass: 700, suspension_stiffness: 4e5, tire_stiffness: 1.75e6 },
        { body: 'tractor', position: -2.5, unsprung_mass: 1100, suspension_stiffness: 1e6, tire_stiffness: 3.5e6 },
        { body: 'trailer', position: -1.8, unsprung_mass: 750, suspension_stiffness: 7.5e5, tire_stiffness: 3.5e6 },
        { body: 'trailer', position: -2.9, unsprung_mass: 750, suspension_stiffness: 7.5e5, tire_stiffness: 3.5e6 },
        { body: 'trailer', position: -4.0, unsprung_mass: 750, suspension_stiffness: 7.5e5, tire_stiffness: 3.5e6 },
      ],
    },
    road: [{ shape: 'cosine', depth: 0.01, width: 0.6, offset: 0 }],
    speed: 20,
    curves: { b_over_v: { min: 0.005, max: 1.0, points: 200 }, speed: { min: 2, max: 40, points: 200 } },
  },
};

// The quarter car of examples/matrices-quarter-car.json, for the editor.
export const MATRICES_EXAMPLE = {
  model: 'matrices',
  mass: [[36000, 0], [0, 4000]],
  free_stiffness: [[8e6, -8e6], [-8e6, 8e6]],
  sensor: [[0, 1]],
  contact_stiffness: [[2.4e7]],
  contact_positions: [0],
  gravity_dofs: [1, 1],
};

// A vehicle as the editor shows it: one row of a matrix, or one axle, a line.
export function formatMatrices(v) {
  const lines = ['{'];
  const keys = Object.keys(v);
  keys.forEach((k, i) => {
    const val = v[k];
    let text;
    if (Array.isArray(val) && val.length > 0 && val[0] !== null && typeof val[0] === 'object') {
      text = `[\n    ${val.map((row) => JSON.stringify(row)).join(',\n    ')}\n  ]`;
    } else {
      text = JSON.stringify(val);
    }
    lines.push(`  ${JSON.stringify(k)}: ${text}${i < keys.length - 1 ? ',' : ''}`);
  });
  lines.push('}');
  return lines.join('\n');
}
