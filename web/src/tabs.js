// tabs: the result panels as a tab list (WAI-ARIA tabs: the arrow keys,
// Home and End move between tabs; Tab goes into the panel).

import { h } from './dom.js';
import { ctx } from './context.js';
import { redrawIn } from './plots.js';

let current = null;
const tabs = {};

// list: the tablist element; panels: [[name, title, element]].
export function makeTabs(list, panels) {
  for (const [name, title, panel] of panels) {
    const tab = h('button', {
      type: 'button', role: 'tab', id: `tab-${name}`, 'aria-controls': panel.id,
      'aria-selected': 'false', tabindex: '-1', dataset: { tab: name },
    }, title);
    panel.setAttribute('aria-labelledby', tab.id);
    panel.tabIndex = 0;
    tab.addEventListener('click', () => showTab(name, true));
    tab.addEventListener('keydown', (ev) => {
      const names = Object.keys(tabs);
      let i = names.indexOf(name);
      if (ev.key === 'ArrowRight') i = (i + 1) % names.length;
      else if (ev.key === 'ArrowLeft') i = (i - 1 + names.length) % names.length;
      else if (ev.key === 'Home') i = 0;
      else if (ev.key === 'End') i = names.length - 1;
      else return;
      ev.preventDefault();
      showTab(names[i], true);
    });
    tabs[name] = { tab, panel };
    list.append(tab);
  }
}

export function showTab(name, focus = false) {
  if (!tabs[name]) return;
  for (const [k, { tab, panel }] of Object.entries(tabs)) {
    const on = k === name;
    tab.setAttribute('aria-selected', String(on));
    tab.tabIndex = on ? 0 : -1;
    panel.hidden = !on;
  }
  current = name;
  if (focus) tabs[name].tab.focus();
  redrawIn(tabs[name].panel);
  ctx.emit('tab', name);
  ctx.share.update();
}

export const currentTab = () => current;
