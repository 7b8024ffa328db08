// study-panel: the study tab.  mount(root) builds it; it reads the scenario
// from ctx (context.js).

import { h } from './dom.js';
import { ctx } from './context.js';

export function mount(root) {
  root.append(h('p', { class: 'note' }, 'Compute a scenario first.'));
  ctx.on('computed', () => {});
}
