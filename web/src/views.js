// views: the result panels of the scenario.
export const viewOptions = { state: { width: 'b' }, onChange: () => {} };
export function drawOverview() {}
export function drawLoads() {}
export function drawSpectrum() {}
export function drawCurves() {}
export function clearViews() {}
