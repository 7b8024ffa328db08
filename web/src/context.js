// context: what the page's panels share.  main.js computes the scenario
// (every vehicle of the fleet over the road, POST /coefficients and POST
// /simulate); the bridge and study panels (bridge-panel.js,
// study-panel.js) read it from here, and the spectrum reads the bridge's
// frequencies.  Events: 'computed' (ctx.last changed), 'bridge' (ctx.bridge
// changed), 'tab' (a panel was shown: its name).

const handlers = {};
const shared = {};

export const ctx = {
  // The last scenario computed without error: {runs: [{name, body, map,
  // res, sim}]}, body the /coefficients request document of that vehicle
  // (vehicle, irregularity, speed in m/s, frequency_tolerance, curves),
  // res its answer, sim its /simulate answer or null.
  last: null,
  // The last POST /bridges answer shown, or null.
  bridge: null,

  on(event, fn) {
    (handlers[event] ??= []).push(fn);
  },
  emit(event, data) {
    for (const fn of handlers[event] ?? []) fn(data);
  },

  // Set by main.js: shows a problem document by the fields of map (a
  // FieldMap) and above the results, labelled label.
  showProblem: () => {},
  // Set by main.js: the status line under the results' title.
  setStatus: () => {},
  // Set by main.js: replaces the scenario panel's content with scenario
  // ({units, vehicles: [{preset} | {vehicle}], road, speed (m/s), ...}:
  // what main.js registers under "scenario") and computes it; returns the
  // promise of that computation.
  loadScenario: async () => {},

  // The scenario in the URL: each panel registers what it keeps
  // ({get: () => JSON-able, set: (state) => void}); update() rewrites the
  // page's fragment.
  share: {
    register(name, part) {
      shared[name] = part;
    },
    collect() {
      const out = {};
      for (const [k, p] of Object.entries(shared)) {
        const s = p.get();
        if (s !== undefined && s !== null) out[k] = s;
      }
      return out;
    },
    restore(state) {
      for (const [k, p] of Object.entries(shared)) {
        if (state && k in state) p.set(state[k]);
      }
    },
    update: () => {},
  },
};
