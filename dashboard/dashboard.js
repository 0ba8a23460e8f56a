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
    // [{session, kind, object, variant, transport, name, frames, operations, queued}]:
    // kind "object" (a pbd session) or "predictor" (object = the predictor's name).
    const list = Array.isArray(body) ? body : [];
    const sessions = new Map(list.map((s) => [String(s.session), s]));
    // A session leaves /sessions when it ends; the watched one stays listed.
    const watched = state.sessions.get(state.selected);
    if (watched && !sessions.has(state.selected)) sessions.set(state.selected, { ...watched, ended: true });
    state.sessions = sessions;
    renderSessionList();
    setStatus(`connected: ${list.length} live session${list.length === 1 ? '' : 's'}`);
    if (state.selected === null && list.length > 0) select(String(list[0].session));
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
    li.dataset.kind = s.kind || 'object';
    const predictor = s.kind === 'predictor';
    li.textContent = `${id} ${predictor ? 'predictor ' : ''}${s.object || ''}` +
                     `${s.variant ? ' (' + s.variant + ')' : ''}`;
    const small = document.createElement('small');
    small.textContent = `${s.name ? s.name + ', ' : ''}${s.transport || ''} ${s.frames ?? 0} frames` +
                        (predictor ? '' : `, ${s.operations ?? 0} operations`) + (s.ended ? ', ended' : '');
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
  $('session-title').textContent = `Session ${id}` +
      (s.object ? `: ${s.kind === 'predictor' ? 'predictor ' : ''}${s.object}` : '');
  $('session-info').textContent = '';
  $('plan').replaceChildren();
  $('plan-empty').hidden = false;
  showKind(s.kind === 'predictor');
  $('events').replaceChildren();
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

// A predictor session shows its predicted motion; a pbd session its
// primitives, operation probabilities and plan.
function showKind(predictor) {
  $('prediction-panel').hidden = !predictor;
  for (const e of document.querySelectorAll('.pbd-only')) e.hidden = predictor;
}

function note(text) {
  const ul = $('events');
  const li = document.createElement('li');
  li.textContent = text;
  ul.appendChild(li);
  while (ul.children.length > 20) ul.removeChild(ul.firstChild);
}

// The events of each series, kept sorted by time: primitive changes of
// different streams arrive out of time order (hand_z is known up to 0.45 s
// after its time, docs/pbd.md section 5.1), so each series is its own list and
// the columns uPlot wants (one shared, sorted x) are built at redraw time, a
// series holding its last value until its next event (a step plot).
class Series {
  constructor() {
    this.names = [];
    this.events = new Map();  // name -> [[t, y], ...] sorted by t
  }
  add(name, t, y) {
    if (!this.events.has(name)) {
      this.events.set(name, []);
      this.names.push(name);
    }
    const list = this.events.get(name);
    let i = list.length;
    while (i > 0 && list[i - 1][0] > t) --i;
    list.splice(i, 0, [t, y]);
    if (list.length > MAX_POINTS) list.shift();
  }
  data() {
    const times = new Set();
    for (const list of this.events.values()) for (const [t] of list) times.add(t);
    const x = [...times].sort((a, b) => a - b);
    const ys = this.names.map((name) => {
      const list = this.events.get(name);
      const y = new Array(x.length);
      let k = -1;
      for (let i = 0; i < x.length; ++i) {
        while (k + 1 < list.length && list[k + 1][0] <= x[i]) ++k;
        y[i] = k >= 0 ? list[k][1] : null;
      }
      return y;
    });
    return [x, ...ys];
  }
}

const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
                 '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];

class Plot {
  // kind 'lines' (probabilities in [0, 1]) or 'steps' (primitive lanes).
  constructor(element, kind) {
    this.element = element;
    this.kind = kind;
    this.series = new Series();
    this.plot = null;
    this.seriesCount = -1;
    this.dirty = false;
    this.lanes = new Map();  // steps: variable -> its symbols, in order seen
  }
  options() {
    const steps = this.kind === 'steps';
    const series = [{ label: 't (s)' }];
    this.series.names.forEach((name, i) => {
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
    // The rank among the symbols seen so far: a new symbol may move the
    // lane's earlier levels, which is acceptable for a live strip chart.
    const rank = symbols.indexOf(symbol) / Math.max(1, symbols.length - 1);
    this.series.add(name, t, lane + 0.8 * rank);
    this.dirty = true;
  }
  push(t, values) {
    for (const [name, y] of Object.entries(values)) this.series.add(name, t, y);
    this.dirty = true;
  }
  redraw() {
    if (!this.dirty) return;
    this.dirty = false;
    const data = this.series.data();
    if (this.series.names.length !== this.seriesCount) {
      // A new series: uPlot's series are fixed at construction, so rebuild.
      if (this.plot) this.plot.destroy();
      this.seriesCount = this.series.names.length;
      this.plot = new uPlot(this.options(), data, this.element);
    } else {
      this.plot.setData(data);
    }
    // For people and the browser test: how many points the plot holds.
    this.element.dataset.points = String(data[0].length);
  }
  destroy() { if (this.plot) this.plot.destroy(); this.element.replaceChildren(); }
}

// The predicted motion of one channel of a predictor session: the frames
// the session received (each prediction message carries its frame's values)
// and seed 004's eq. 2 prediction at the horizon -- the prediction made at
// frame n is of frame n + L (welcome's horizon_frames) -- as its mean with an
// envelope of 2 standard deviations, the square root of the covariance's
// diagonal. x is the frame number; the last MAX_POINTS frames are kept.
class PredictionPlot {
  constructor(element) {
    this.element = element;
    this.history = [];  // [{n, values, mean, sd}] in frame order
    this.channels = [];
    this.channel = 0;
    this.horizon = 0;
    this.plot = null;
    this.dirty = false;
  }
  setChannels(channels, horizon) {
    this.channels = channels;
    this.horizon = Number(horizon) || 0;
    const select = $('prediction-channel');
    select.replaceChildren(...channels.map((name, i) => {
      const o = document.createElement('option');
      o.value = String(i);
      o.textContent = name;
      return o;
    }));
    select.onchange = () => this.setChannel(Number(select.value));
  }
  setChannel(k) {
    this.channel = k;
    if (this.plot) this.plot.destroy();
    this.plot = null;
    this.dirty = true;
    this.redraw();
  }
  push(m) {
    const sd = Array.isArray(m.covariance) ? m.covariance.map((row, i) => Math.sqrt(Math.max(0, row[i]))) : null;
    this.history.push({ n: m.frame, values: m.values || [], mean: m.mean, sd });
    if (this.history.length > MAX_POINTS) this.history.shift();
    this.dirty = true;
  }
  data() {
    const k = this.channel;
    const rows = new Map();  // x -> [frame value, mean, mean + 2 sd, mean - 2 sd]
    const row = (x) => {
      if (!rows.has(x)) rows.set(x, [null, null, null, null]);
      return rows.get(x);
    };
    for (const h of this.history) {
      if (typeof h.values[k] === 'number') row(h.n)[0] = h.values[k];
      if (Array.isArray(h.mean) && h.sd) {
        const r = row(h.n + this.horizon);
        r[1] = h.mean[k];
        r[2] = h.mean[k] + 2 * h.sd[k];
        r[3] = h.mean[k] - 2 * h.sd[k];
      }
    }
    const x = [...rows.keys()].sort((a, b) => a - b);
    return [x, ...[0, 1, 2, 3].map((i) => x.map((v) => rows.get(v)[i]))];
  }
  options() {
    const name = this.channels[this.channel] || `channel ${this.channel}`;
    const line = (label, stroke, extra) => ({ label, stroke, width: 1.5, spanGaps: true, points: { show: false }, ...extra });
    return {
      width: Math.max(300, this.element.clientWidth),
      height: 260,
      series: [
        { label: 'frame' },
        line(`${name} (frames)`, PALETTE[0]),
        line(`${name} predicted`, PALETTE[1], { dash: [6, 3] }),
        line('+2 sd', 'rgba(255,127,14,0.4)', { width: 1 }),
        line('-2 sd', 'rgba(255,127,14,0.4)', { width: 1 }),
      ],
      bands: [{ series: [3, 4], fill: 'rgba(255,127,14,0.12)' }],
      scales: { x: { time: false } },
      axes: [{ label: 'frame' }, { label: name }],
      legend: { live: false },
    };
  }
  redraw() {
    if (!this.dirty) return;
    this.dirty = false;
    const data = this.data();
    if (!this.plot) {
      this.plot = new uPlot(this.options(), data, this.element);
    } else {
      this.plot.setData(data);
    }
    // For people and the browser test: the frames and predictions it holds.
    this.element.dataset.points = String(data[0].length);
    this.element.dataset.predictions = String(data[2].filter((v) => v !== null).length);
  }
  destroy() { if (this.plot) this.plot.destroy(); this.element.replaceChildren(); }
}

class SessionView {
  constructor() {
    this.primitives = new Plot($('primitives-plot'), 'steps');
    this.probabilities = new Plot($('probabilities-plot'), 'lines');
    this.prediction = new PredictionPlot($('prediction-plot'));
    this.timer = setInterval(() => this.redraw(), REDRAW_MS);
    this.frames = 0;
  }
  destroy() {
    clearInterval(this.timer);
    this.primitives.destroy();
    this.probabilities.destroy();
    this.prediction.destroy();
  }
  redraw() {
    this.primitives.redraw();
    this.probabilities.redraw();
    this.prediction.redraw();
  }
  // One server message of the session (docs/schemas/serve-message-v1.schema.json).
  apply(m) {
    switch (m.type) {
      case 'welcome':
        if (m.predictor !== undefined) {
          // A seed-004 predictor session (docs/serve.md section 8).
          showKind(true);
          this.prediction.setChannels(m.channels || [], m.horizon_frames);
          $('session-info').textContent = `predictor ${m.predictor}, ${(m.channels || []).length} channels, ` +
              `horizon ${m.horizon_frames ?? '?'} frames (schema v${m.version ?? '?'})`;
          break;
        }
        showKind(false);
        $('session-info').textContent = `object ${m.object || '?'}` +
            (m.variant ? `, variant ${m.variant}` : '') + ` (schema v${m.version ?? '?'})`;
        break;
      case 'primitives':
        // {time_s, changes: [{stream, symbol, time_s}]}: the changes this frame made known.
        for (const c of m.changes || []) this.primitives.pushSymbol(c.time_s, c.stream, String(c.symbol));
        break;
      case 'probabilities':
        // {time_s, window_end_s, operations: {code: p}}: Algorithm 1's fitted
        // transition probabilities at the end of the last window.
        this.probabilities.push(m.window_end_s ?? m.time_s, m.operations || {});
        break;
      case 'operation':
        this.addOperation(m);
        break;
      case 'plan':
        this.setPlan(m.steps || []);
        if (m.final) {
          $('session-info').textContent += `; final plan: process ${m.process ?? 'rejected'}` +
              (typeof m.confidence === 'number' ? ` (confidence ${(100 * m.confidence).toFixed(0)} %)` : '');
        }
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
  // A committed operation: the plan message that follows lists it too, so it
  // is noted with its start and score rather than added to the plan.
  addOperation(m) {
    note(`committed ${describeStep(m)}, score ${fmt(m.score)}`);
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
  // {time_s, frame, node, label, next, p_next, state, primitive, mean, covariance, values}
  addPrediction(m) {
    this.prediction.push(m);
    const node = m.node >= 0 ? `node ${m.node}${m.label ? ' (' + m.label + ')' : ''}` : 'no primitive yet';
    $('prediction-info').textContent = `frame ${m.frame} at ${fmt(m.time_s)} s: ${node}` +
        (m.next >= 0 ? `, next node ${m.next} (p ${fmt(m.p_next)})` : '');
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

// Session starts and ends (the watch without a session) refresh the list at
// once; the poll keeps the frame counts current and recovers after a restart.
function watchSessions() {
  const url = new URL('/ws/watch', window.location.href);
  url.protocol = url.protocol === 'https:' ? 'wss:' : 'ws:';
  const ws = new WebSocket(url);
  ws.onmessage = () => pollSessions();
  ws.onclose = () => setTimeout(watchSessions, POLL_MS);
}

pollSessions();
setInterval(pollSessions, POLL_MS);
watchSessions();
