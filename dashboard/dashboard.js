// SPDX-License-Identifier: Apache-2.0
// The live dashboard of `apprentice serve` (docs/serve.md, "Dashboard").
//
// Data flow: GET /sessions (polled every 2 s) gives the session list; the
// selected session is watched over the read-only WebSocket /ws/watch?session=ID,
// which receives a copy of every server message of that session (schema
// docs/schemas/serve-message-v1.schema.json). The page keeps at most
// MAX_POINTS points per plot (older ones scroll out) so an 8-hour stream does
// not grow the page without bound.
'use strict';

const MAX_POINTS = 4000;
const POLL_MS = 2000;
const REDRAW_MS = 250;  // plots are redrawn at most 4 times a second

const state = {
  sessions: new Map(),  // id -> the /sessions entry
  selected: null,       // id of the watched session
  watch: null,          // its WebSocket
  view: null,           // the watched session's plots and plan
};

function $(id) { return document.getElementById(id); }

function setStatus(text) { $('status').textContent = text; }

// --- session list ----------------------------------------------------------

async function pollSessions() {
  try {
    const response = await fetch('/sessions', { cache: 'no-store' });
    if (!response.ok) throw new Error(`HTTP ${response.status}`);
    const body = await response.json();
    const list = Array.isArray(body) ? body : (body.sessions || []);
    state.sessions = new Map(list.map((s) => [String(s.id), s]));
    renderSessionList();
    setStatus(`connected: ${list.length} session${list.length === 1 ? '' : 's'}`);
    if (state.selected === null && list.length > 0) select(String(list[0].id));
  } catch (error) {
    setStatus(`server unreachable (${error.message}); retrying`);
  }
}

function renderSessionList() {
  const ul = $('sessions');
  ul.replaceChildren();
  for (const [id, s] of state.sessions) {
    const li = document.createElement('li');
    li.dataset.session = id;
    li.className = (id === state.selected ? 'selected ' : '') + (s.ended ? 'ended' : '');
    li.textContent = `#${id} ${s.object || ''}`;
    const small = document.createElement('small');
    const frames = s.frames_in ?? s.frames ?? 0;
    const ops = s.operations ?? s.committed ?? '';
    small.textContent = `${frames} frames` + (ops !== '' ? `, ${ops} operations` : '') +
                        (s.ended ? ', ended' : '');
    li.appendChild(small);
    li.addEventListener('click', () => select(id));
    ul.appendChild(li);
  }
  $('no-sessions').hidden = state.sessions.size > 0;
}

// --- one watched session ---------------------------------------------------

function select(id) {
  if (state.selected === id) return;
  if (state.watch) state.watch.close();
  state.selected = id;
  renderSessionList();
  const s = state.sessions.get(id) || {};
  $('session').hidden = false;
  $('session-title').textContent = `Session #${id}` + (s.object ? `: ${s.object}` : '');
  $('session-info').textContent = '';
  $('plan').replaceChildren();
  $('plan-empty').hidden = false;
  $('predictions').replaceChildren();
  $('predictions-panel').hidden = true;
  $('errors').replaceChildren();
  if (state.view) state.view.destroy();
  state.view = new SessionView();
  const url = new URL(`/ws/watch?session=${encodeURIComponent(id)}`, window.location.href);
  url.protocol = url.protocol === 'https:' ? 'wss:' : 'ws:';
  const ws = new WebSocket(url);
  state.watch = ws;
  ws.onmessage = (event) => {
    if (state.watch !== ws) return;
    let message;
    try {
      message = JSON.parse(event.data);
    } catch (error) {
      note(`unreadable message: ${error.message}`);
      return;
    }
    state.view.apply(message);
  };
  ws.onclose = () => {
    if (state.watch === ws) $('session-info').textContent += ' (watch closed)';
  };
}

function note(text) {
  const ul = $('errors');
  const li = document.createElement('li');
  li.textContent = text;
  ul.appendChild(li);
  while (ul.children.length > 20) ul.removeChild(ul.firstChild);
}

// A growing set of columns for uPlot: x (seconds) and one y column per
// series; series appear when first named (an operation, a primitive variable).
class Columns {
  constructor() {
    this.names = [];
    this.index = new Map();
    this.x = [];
    this.ys = [];
  }
  seriesOf(name) {
    if (!this.index.has(name)) {
      this.index.set(name, this.names.length);
      this.names.push(name);
      // Earlier points of a new series are gaps (null), as uPlot expects.
      this.ys.push(new Array(this.x.length).fill(null));
    }
    return this.index.get(name);
  }
  // Appends one point at time t with values {name: y}; a series not named
  // repeats its last value (a step plot holds its level until it changes).
  push(t, values) {
    for (const name of Object.keys(values)) this.seriesOf(name);
    this.x.push(t);
    this.ys.forEach((ys, i) => {
      const name = this.names[i];
      const last = ys.length > 0 ? ys[ys.length - 1] : null;
      ys.push(name in values ? values[name] : last);
    });
    if (this.x.length > MAX_POINTS) {
      this.x.shift();
      this.ys.forEach((ys) => ys.shift());
    }
  }
  data() { return [this.x, ...this.ys]; }
}

const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
                 '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];

class Plot {
  // kind 'lines' (probabilities in [0, 1]) or 'steps' (primitive lanes).
  constructor(element, kind) {
    this.element = element;
    this.kind = kind;
    this.columns = new Columns();
    this.plot = null;
    this.seriesCount = -1;
    this.dirty = false;
    this.lanes = new Map();  // steps: variable -> its symbols, in order seen
  }
  options() {
    const steps = this.kind === 'steps';
    const series = [{ label: 't (s)' }];
    this.columns.names.forEach((name, i) => {
      series.push({
        label: name,
        stroke: PALETTE[i % PALETTE.length],
        width: 1.5,
        spanGaps: false,
        paths: steps ? uPlot.paths.stepped({ align: 1 }) : undefined,
        points: { show: false },
      });
    });
    return {
      width: Math.max(300, this.element.clientWidth),
      height: 220,
      series,
      scales: { x: { time: false }, y: steps ? { auto: true } : { range: [0, 1] } },
      axes: [{ label: 'time (s)' }, { label: steps ? 'variable lane' : 'probability' }],
      legend: { live: false },
    };
  }
  // Primitive variable `name` took `symbol` at time t: drawn in its own lane
  // (lane k spans [k, k + 0.8]) at the symbol's rank among those seen.
  pushSymbol(t, name, symbol) {
    if (!this.lanes.has(name)) this.lanes.set(name, []);
    const symbols = this.lanes.get(name);
    if (!symbols.includes(symbol)) symbols.push(symbol);
    const lane = [...this.lanes.keys()].indexOf(name);
    const rank = symbols.indexOf(symbol) / Math.max(1, symbols.length - 1);
    this.columns.push(t, { [name]: lane + 0.8 * rank });
    this.dirty = true;
  }
  push(t, values) {
    this.columns.push(t, values);
    this.dirty = true;
  }
  points() { return this.columns.x.length; }
  redraw() {
    if (!this.dirty) return;
    this.dirty = false;
    if (this.columns.names.length !== this.seriesCount) {
      // A new series: uPlot's series are fixed at construction, so rebuild.
      if (this.plot) this.plot.destroy();
      this.seriesCount = this.columns.names.length;
      this.plot = new uPlot(this.options(), this.columns.data(), this.element);
    } else {
      this.plot.setData(this.columns.data());
    }
    this.element.dataset.points = String(this.points());
  }
  destroy() { if (this.plot) this.plot.destroy(); this.element.replaceChildren(); }
}

class SessionView {
  constructor() {
    this.primitives = new Plot($('primitives-plot'), 'steps');
    this.probabilities = new Plot($('probabilities-plot'), 'lines');
    this.timer = setInterval(() => this.redraw(), REDRAW_MS);
    this.frames = 0;
  }
  destroy() {
    clearInterval(this.timer);
    this.primitives.destroy();
    this.probabilities.destroy();
  }
  redraw() {
    this.primitives.redraw();
    this.probabilities.redraw();
  }
  // One server message of the session (docs/schemas/serve-message-v1.schema.json).
  apply(m) {
    switch (m.type) {
      case 'welcome':
        $('session-info').textContent = `object ${m.object || '?'}` +
            (m.variant ? `, variant ${m.variant}` : '') + ` (schema v${m.version ?? '?'})`;
        break;
      case 'primitives':
        // {t, changes: {variable: symbol}}: the primitive streams that changed.
        for (const [name, symbol] of Object.entries(m.changes || {})) {
          this.primitives.pushSymbol(m.t, name, String(symbol));
        }
        break;
      case 'probabilities':
        // {t, operations: {code: p}}: the operation probabilities now.
        this.probabilities.push(m.t, m.operations || {});
        break;
      case 'operation':
        this.addOperation(m);
        break;
      case 'plan':
        this.setPlan(m.steps || []);
        break;
      case 'prediction':
        this.addPrediction(m);
        break;
      case 'error':
        note(`error at message ${m.line ?? '?'}: ${m.field ? m.field + ': ' : ''}` +
             `${m.message || ''}${m.expected ? ` (expected ${m.expected}, found ${m.found})` : ''}`);
        break;
      case 'backpressure':
      case 'end':
        note(`${m.type}: ${m.message || m.reason || ''}`);
        break;
      default:
        break;
    }
  }
  addOperation(m) {
    const li = document.createElement('li');
    li.className = 'operation';
    li.textContent = describeStep(m);
    $('plan').appendChild(li);
    $('plan-empty').hidden = true;
  }
  setPlan(steps) {
    const items = steps.map((s) => {
      const li = document.createElement('li');
      li.className = 'operation';
      li.textContent = describeStep(s);
      return li;
    });
    $('plan').replaceChildren(...items);
    $('plan-empty').hidden = items.length > 0;
  }
  addPrediction(m) {
    $('predictions-panel').hidden = false;
    const ul = $('predictions');
    const li = document.createElement('li');
    li.textContent = `t = ${fmt(m.t)} s: ${m.next || m.node || ''}` +
                     (m.horizon_s !== undefined ? ` in ${fmt(m.horizon_s)} s` : '');
    ul.prepend(li);
    while (ul.children.length > 10) ul.removeChild(ul.lastChild);
  }
}

function fmt(x) { return typeof x === 'number' ? x.toFixed(2) : String(x ?? '?'); }

function describeStep(s) {
  const code = s.operation || s.code || '?';
  const name = s.name && s.name !== code ? ` ${s.name}` : '';
  const when = s.start_s !== undefined ? ` at ${fmt(s.start_s)} s` : '';
  const where = s.location ? ` (${s.location})` : '';
  return `${code}${name}${when}${where}`;
}

pollSessions();
setInterval(pollSessions, POLL_MS);
