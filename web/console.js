// The operator console of the vehicle service (docs/console.md). A front end
// only: it draws what /api/scene and the event stream /api/events say and
// sends the operator's commands to the API; every decision is the service's.
// World frame = tracker frame, mm and rad; the map's y axis points up.
'use strict';

const SVGNS = 'http://www.w3.org/2000/svg';
const $ = (id) => document.getElementById(id);
const map = $('map');
const world = $('world');

const ui = {
  scene: null,
  state: null,
  connected: false,
  view: { scale: 0.2, tx: 0, ty: 0 },  // screen = (x * scale + tx, -y * scale + ty)
  tool: 'goal',
  via: [],               // pending via points (shift-click) before sending
  obstacles: [],         // the server's virtual obstacles (as last seen)
  draft: null,           // what a drag is drawing or moving
  selected: -1,
  seenEvent: 0,
  lastMission: null,
  samples: [],           // telemetry: {t, speed, error, wheels}
  frame: false,
};
window.mecanum = ui;     // for tests and curious operators (ui.render() draws ui.state)

// ------------------------------------------------------------ helpers

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}
const pts = (list) => list.map((p) => `${p[0]},${p[1]}`).join(' ');
const fmt = (v, d = 0) => (v === null || v === undefined || !isFinite(v) ? '–' : Number(v).toFixed(d));

function toWorld(clientX, clientY) {
  const r = map.getBoundingClientRect();
  const v = ui.view;
  return { x: (clientX - r.left - v.tx) / v.scale, y: -(clientY - r.top - v.ty) / v.scale };
}
ui.toWorld = toWorld;
ui.toClient = (x, y) => {
  const r = map.getBoundingClientRect();
  return { x: r.left + x * ui.view.scale + ui.view.tx, y: r.top - y * ui.view.scale + ui.view.ty };
};

function applyView() {
  const v = ui.view;
  world.setAttribute('transform', `matrix(${v.scale} 0 0 ${-v.scale} ${v.tx} ${v.ty})`);
  drawScaleBar();
}

function fit() {
  if (!ui.scene) return;
  const w = ui.scene.workspace;
  const r = map.getBoundingClientRect();
  const pad = 20;
  const s = Math.min((r.width - 2 * pad) / (w.xmax - w.xmin), (r.height - 2 * pad) / (w.ymax - w.ymin));
  ui.view.scale = s > 0 ? s : 0.1;
  ui.view.tx = r.width / 2 - ((w.xmin + w.xmax) / 2) * ui.view.scale;
  ui.view.ty = r.height / 2 + ((w.ymin + w.ymax) / 2) * ui.view.scale;
  applyView();
}

function drawScaleBar() {
  const r = map.getBoundingClientRect();
  // The largest 1-2-5 length that fits in about 150 px.
  const target = 150 / ui.view.scale;
  const p = Math.pow(10, Math.floor(Math.log10(target)));
  const len = [5, 2, 1].map((m) => m * p).find((l) => l <= target) || p;
  const px = len * ui.view.scale;
  const x0 = r.width - px - 20, y0 = r.height - 20;
  const line = $('scale-line');
  line.setAttribute('x1', x0); line.setAttribute('x2', x0 + px);
  line.setAttribute('y1', y0); line.setAttribute('y2', y0);
  const text = $('scale-text');
  text.setAttribute('x', x0); text.setAttribute('y', y0 - 6);
  text.textContent = len >= 1000 ? `${len / 1000} m (${len} mm)` : `${len} mm`;
}

function say(text, ok = false) {
  const m = $('message');
  m.textContent = text;
  m.className = ok ? 'message ok' : 'message';
  m.hidden = false;
  clearTimeout(say.timer);
  say.timer = setTimeout(() => { m.hidden = true; }, ok ? 2500 : 8000);
}

// Every command: the server's answer is shown, a refusal with its message.
async function api(method, path, body) {
  let res;
  try {
    res = await fetch(path, {
      method,
      headers: body === undefined ? {} : { 'Content-Type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (e) {
    say(`${method} ${path}: the service does not answer (${e.message})`);
    return null;
  }
  let data = null;
  try { data = await res.json(); } catch (e) { data = null; }
  if (!res.ok) {
    say(`refused (${res.status}): ${data && data.error ? data.error : res.statusText}`);
    return null;
  }
  return data || {};
}

// ------------------------------------------------------------ the scene

function obstacleShape(o, cls, parent, grow = 0) {
  if (o.type === 'circle') return el('circle', { cx: o.x, cy: o.y, r: o.r + grow, class: cls }, parent);
  return el('polygon', { points: pts(o.points), class: cls }, parent);
}

// Inflation: a circle grows by the radius; a polygon's Minkowski sum with a
// disc is the polygon stroked 2 x radius wide with round joins.
function inflated(o, grow, clsPoly, clsCircle, parent) {
  if (o.type === 'circle') return el('circle', { cx: o.x, cy: o.y, r: o.r + grow, class: clsCircle }, parent);
  const p = el('polygon', { points: pts(o.points), class: clsPoly, 'stroke-width': 2 * grow }, parent);
  const f = el('polygon', { points: pts(o.points), class: clsCircle }, parent);
  return [p, f];
}

function drawScene() {
  const s = ui.scene;
  const ws = $('layer-workspace'), inf = $('layer-inflation'), obs = $('layer-obstacles');
  ws.replaceChildren(); inf.replaceChildren(); obs.replaceChildren();
  const w = s.workspace, m = s.safety_margin;
  el('rect', { x: w.xmin, y: w.ymin, width: w.xmax - w.xmin, height: w.ymax - w.ymin, class: 'workspace' }, ws);
  if (m > 0)
    el('rect', { x: w.xmin + m, y: w.ymin + m, width: w.xmax - w.xmin - 2 * m, height: w.ymax - w.ymin - 2 * m, class: 'workspace-margin' }, ws);
  for (const o of s.obstacles) inflated(o, s.vehicle_radius + m, 'margin', 'margin-c', inf);
  for (const o of s.obstacles) inflated(o, s.vehicle_radius, 'inflation', 'inflation-c', inf);
  for (const o of s.obstacles) obstacleShape(o, 'obstacle', obs);
  const r = s.vehicle_radius;
  $('vehicle-outline').setAttribute('r', r);
  $('vehicle-heading').setAttribute('d', `M ${r} 0 L ${r * 0.45} ${r * 0.3} L ${r * 0.45} ${-r * 0.3} Z`);
  $('truth-outline').setAttribute('r', r);
  const th = $('truth-heading');
  th.setAttribute('x1', 0); th.setAttribute('y1', 0); th.setAttribute('x2', r); th.setAttribute('y2', 0);
}

function drawVirtual() {
  const layer = $('layer-virtual');
  layer.replaceChildren();
  const list = ui.draft && ui.draft.kind === 'move' ? ui.draft.preview : ui.obstacles;
  const s = ui.scene;
  list.forEach((o) => inflated(o, s ? s.vehicle_radius : 0, 'virtual-infl', 'virtual-infl-c', layer));
  list.forEach((o, i) => {
    const e = obstacleShape(o, i === ui.selected ? 'virtual selected' : 'virtual', layer);
    e.dataset.index = i;
  });
}

// The sensor layers of /api/state (docs/api.md): sonar cones, the obstacle
// layer's points, the protective and warning fields. Drawn as the service
// reports them (world frame); an older service without them draws nothing.
const list = (v) => (Array.isArray(v) ? v : []);
const isPoint = (p) => Array.isArray(p) && p.length >= 2 && isFinite(p[0]) && isFinite(p[1]);
const arcPoint = (c, r, a) => `${c.x + r * Math.cos(a)} ${c.y + r * Math.sin(a)}`;

function drawSensors(st) {
  const fields = $('layer-fields'), sonars = $('layer-sonars'), det = $('layer-detected');
  fields.replaceChildren(); sonars.replaceChildren(); det.replaceChildren();
  const f = st.fields && typeof st.fields === 'object' ? st.fields : {};
  // The warning field encloses the protective one: drawn first, below it.
  for (const [key, cls] of [['warning', 'field-warning'], ['protective', 'field-protective']]) {
    const poly = list(f[key]).filter(isPoint);
    if (poly.length >= 3) el('polygon', { points: pts(poly), class: cls, 'data-field': key }, fields);
  }
  for (const s of list(st.sonars)) {
    const p = s && s.pose;
    if (!p || !isFinite(p.x) || !isFinite(p.y) || !isFinite(p.phi) || !isFinite(s.range_max) || !isFinite(s.fov)) continue;
    const status = ['echo', 'clear', 'dead', 'stale'].includes(s.status) ? s.status : 'stale';
    const a0 = p.phi - s.fov / 2, a1 = p.phi + s.fov / 2, R = s.range_max;
    const cone = el('path', { class: `sonar ${status}`, 'data-address': s.address, 'data-status': status,
      d: `M ${p.x} ${p.y} L ${arcPoint(p, R, a0)} A ${R} ${R} 0 0 1 ${arcPoint(p, R, a1)} Z` }, sonars);
    const t = document.createElementNS(SVGNS, 'title');
    t.textContent = `sonar 0x${Number(s.address).toString(16)}: ${status}` +
      (isFinite(s.range) && s.range !== null ? `, ${fmt(s.range)} mm` : '') + (isFinite(s.age_ms) ? `, ${fmt(s.age_ms)} ms old` : '');
    cone.appendChild(t);
    if (s.range !== null && isFinite(s.range) && s.range > 0)
      el('path', { class: 'sonar-echo', 'data-address': s.address,
        d: `M ${arcPoint(p, s.range, a0)} A ${s.range} ${s.range} 0 0 1 ${arcPoint(p, s.range, a1)}` }, sonars);
  }
  for (const q of list(st.detected_obstacles).filter(isPoint))
    el('circle', { cx: q[0], cy: q[1], r: 25, class: 'detected' }, det);
}

function drawMarks(st) {
  const layer = $('layer-marks');
  layer.replaceChildren();
  const m = st && st.mission;
  if (m && !m.ended_t) {
    const g = m.goal;
    el('circle', { cx: g.x, cy: g.y, r: 40, class: 'goal' }, layer);
    el('line', { x1: g.x, y1: g.y, x2: g.x + 120 * Math.cos(g.phi), y2: g.y + 120 * Math.sin(g.phi), class: 'goal' }, layer);
    for (const v of m.via) el('circle', { cx: v[0], cy: v[1], r: 25, class: 'via' }, layer);
  }
  ui.via.forEach((v) => el('circle', { cx: v.x, cy: v.y, r: 30, class: 'pending' }, layer));
}

function drawDraft() {
  const layer = $('layer-draft');
  layer.replaceChildren();
  const d = ui.draft;
  if (!d) return;
  if (d.kind === 'goal') {
    el('circle', { cx: d.a.x, cy: d.a.y, r: 40, class: 'draft-goal' }, layer);
    const phi = d.phi;
    el('line', { x1: d.a.x, y1: d.a.y, x2: d.a.x + 150 * Math.cos(phi), y2: d.a.y + 150 * Math.sin(phi), class: 'draft-goal' }, layer);
  } else if (d.kind === 'circle' || d.kind === 'rect') {
    const o = draftObstacle(d);
    if (o) obstacleShape(o, 'draft', layer);
  }
}

function draftObstacle(d) {
  if (d.kind === 'circle') {
    const r = Math.hypot(d.b.x - d.a.x, d.b.y - d.a.y);
    return r >= 10 ? { type: 'circle', x: round(d.a.x), y: round(d.a.y), r: round(r) } : null;
  }
  const x0 = Math.min(d.a.x, d.b.x), x1 = Math.max(d.a.x, d.b.x);
  const y0 = Math.min(d.a.y, d.b.y), y1 = Math.max(d.a.y, d.b.y);
  if (x1 - x0 < 10 || y1 - y0 < 10) return null;
  return { type: 'polygon', points: [[x0, y0], [x1, y0], [x1, y1], [x0, y1]].map((p) => p.map(round)) };
}
const round = (v) => Math.round(v);

// ------------------------------------------------------------ the state

function place(g, pose, visible = true) {
  if (!pose || !visible) { g.setAttribute('visibility', 'hidden'); return; }
  g.setAttribute('visibility', 'visible');
  g.setAttribute('transform', `translate(${pose.x} ${pose.y}) rotate(${(pose.phi * 180) / Math.PI})`);
}

function render() {
  ui.frame = false;
  const st = ui.state;
  if (!st) return;
  $('path').setAttribute('points', pts(st.path));
  $('trajectory').setAttribute('points', pts(st.trajectory));
  const moving = st.mode === 'moving' || st.mode === 'paused' || st.mode === 'stopping';
  place($('reference'), st.reference, moving);
  place($('vehicle'), st.pose, st.tracker.ok || st.tracker.accepted > 0);
  place($('vehicle-truth'), st.truth, !!st.truth);
  drawMarks(st);
  drawSensors(st);
  const fresh = JSON.stringify(st.virtual_obstacles || []);
  // A state published before our last change may arrive after its answer: it
  // must not bring back what was just deleted. Hold our list until the stream
  // shows it (or 2 s, should another operator have changed it meanwhile).
  const held = ui.obstaclesHeld;
  if (held && (fresh === held.json || performance.now() > held.until)) ui.obstaclesHeld = null;
  if (fresh !== ui.obstaclesJson && !ui.obstaclesHeld) {
    ui.obstaclesJson = fresh;
    ui.obstacles = st.virtual_obstacles || [];
    if (ui.selected >= ui.obstacles.length) ui.selected = -1;
    drawVirtual();
  }
  renderStatus(st);
  drawPlots();
}
ui.render = render;

function renderStatus(st) {
  const badge = $('badge');
  badge.dataset.mode = st.mode;
  badge.textContent = st.mode;
  // The safety state (docs/api.md): a protective stop or a blocked path is said in the badge
  // and in a banner, with the speed limit while slowed.
  const safety = st.safety && typeof st.safety.state === 'string' ? st.safety : null;
  const sb = $('safety');
  if (safety && safety.state !== 'clear') {
    const words = { slow: 'slowed', protective_stop: 'protective stop', blocked: 'blocked' };
    const word = words[safety.state] || safety.state;
    const sub = document.createElement('span');
    sub.className = 'sub';
    sub.textContent = word;
    badge.appendChild(sub);
    badge.dataset.safety = safety.state;
    sb.dataset.state = safety.state;
    sb.textContent = {
      slow: `Slowed by the warning field: at most ${fmt(safety.speed_limit)} mm/s`,
      protective_stop: 'PROTECTIVE STOP — an obstacle is in the protective field; the vehicle waits for it to clear',
      blocked: 'BLOCKED — no way around the detected obstacle; the vehicle waits for it to clear',
    }[safety.state] || `safety: ${safety.state}`;
    sb.hidden = false;
  } else {
    delete badge.dataset.safety;
    sb.hidden = true;
  }
  $('clock').textContent = `t = ${fmt(st.t, 1)} s`;
  const alarm = $('alarm');
  if (st.errors.length) {
    const e = st.errors[st.errors.length - 1];
    alarm.textContent = st.mode === 'estop'
      ? `E-STOP latched — the vehicle is stopped. Press Unlock to clear it.${e.code !== 'estop' ? ` (${e.code}: ${e.message})` : ''}`
      : `FAULT ${e.code}: ${e.message} — the vehicle stopped. Press Unlock to clear it.`;
    alarm.hidden = false;
  } else {
    alarm.hidden = true;
  }
  const pause = $('btn-pause');
  pause.textContent = st.mode === 'paused' ? 'Resume' : 'Pause';
  pause.disabled = !(st.mode === 'moving' || st.mode === 'paused');
  $('btn-cancel').disabled = !(st.mode === 'moving' || st.mode === 'paused');
  $('btn-unlock').disabled = !(st.mode === 'estop' || st.mode === 'fault');
  const m = st.mission;
  if (m) {
    const live = m.ended_t === null;
    $('mission').innerHTML = '';
    $('mission').textContent = `#${m.id} ${m.status}${m.end_reason ? ` (${m.end_reason})` : ''} — goal (${fmt(m.goal.x)}, ${fmt(m.goal.y)}, ${fmt(m.goal.phi, 2)})` +
      (live ? ` — ${fmt(100 * m.progress)} %, ETA ${fmt(m.eta_s, 1)} s, ${m.replans} replans` : '');
    $('progress-bar').style.width = `${100 * m.progress}%`;
  } else {
    $('mission').textContent = 'none — click on the map to set a goal';
  }
  const key = m ? `${m.id}:${m.status}` : '';
  if (key !== ui.lastMission) { ui.lastMission = key; loadMissions(); }
  const log = $('events');
  for (const e of st.events) {
    if (e.seq <= ui.seenEvent) continue;
    ui.seenEvent = e.seq;
    const li = document.createElement('li');
    li.textContent = `[${fmt(e.t, 1)} s] ${e.text}`;
    if (/FAULT|E-STOP|failed/.test(e.text)) li.className = 'fault';
    else if (/replan/i.test(e.text)) li.className = 'replan';
    else if (/protective stop|blocked|slowing to|obstacle protection|clear again/i.test(e.text)) li.className = 'safety';
    log.prepend(li);
    while (log.children.length > 200) log.lastChild.remove();
  }
}

async function loadMissions() {
  const data = await fetch('api/missions').then((r) => r.json()).catch(() => null);
  if (!data) return;
  const list = $('missions');
  list.replaceChildren();
  const ended = data.ended.slice().reverse();
  for (const m of ended) {
    const li = document.createElement('li');
    li.value = m.id;
    li.className = m.status;
    li.textContent = `${m.end_reason || m.status} — (${fmt(m.goal.x)}, ${fmt(m.goal.y)}) in ${fmt(m.ended_t - m.started_t, 1)} s`;
    list.appendChild(li);
  }
}

// ------------------------------------------------------------ telemetry

function sample(st) {
  const w = st.firmware.wheel_speeds || null;
  const last = ui.samples[ui.samples.length - 1];
  if (last && st.t < last.t) ui.samples = [];  // a new service: its clock starts again
  ui.samples.push({ t: st.t, speed: st.speed, error: st.tracking_error, wheels: w });
  while (ui.samples.length && ui.samples[0].t < st.t - 30) ui.samples.shift();
  $('v-speed').textContent = fmt(st.speed);
  $('v-error').textContent = fmt(st.tracking_error, 1);
  // In an E-stop or a fault the firmware is not asked for reports: the last one is old.
  const stale = st.mode === 'estop' || st.mode === 'fault';
  $('v-wheels').textContent = w ? w.map((v) => fmt(v)).join(' / ') + (stale ? ' (last report)' : '') : '–';
}

const wheelColours = ['#1565c0', '#2e7d32', '#ef6c00', '#8e24aa'];
function plot(canvas, series, colours) {
  const c = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height;
  c.clearRect(0, 0, W, H);
  const s = ui.samples;
  if (s.length < 2) return;
  const t1 = s[s.length - 1].t, t0 = t1 - 30;
  let lo = 0, hi = 1;
  for (const p of s) for (const f of series) { const v = f(p); if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
  const y = (v) => H - 4 - ((v - lo) / (hi - lo)) * (H - 8);
  c.strokeStyle = '#ccc'; c.beginPath(); c.moveTo(0, y(0)); c.lineTo(W, y(0)); c.stroke();
  series.forEach((f, k) => {
    c.strokeStyle = colours[k]; c.lineWidth = 1.5; c.beginPath();
    let started = false;
    for (const p of s) {
      const v = f(p);
      if (v === null) continue;
      const x = ((p.t - t0) / 30) * W;
      if (started) c.lineTo(x, y(v)); else { c.moveTo(x, y(v)); started = true; }
    }
    c.stroke();
  });
  c.fillStyle = '#666'; c.font = '10px sans-serif';
  c.fillText(fmt(hi), 2, 10); c.fillText(fmt(lo), 2, H - 2);
}

function drawPlots() {
  const now = performance.now();
  if (now - (drawPlots.last || 0) < 100) return;  // 10 Hz is plenty for a plot
  drawPlots.last = now;
  plot($('plot-speed'), [(p) => p.speed], ['#1565c0']);
  plot($('plot-error'), [(p) => p.error], ['#c62828']);
  plot($('plot-wheels'), [0, 1, 2, 3].map((i) => (p) => (p.wheels ? p.wheels[i] : null)), wheelColours);
}

// ------------------------------------------------------------ connection

async function loadScene() {
  const s = await fetch('api/scene').then((r) => r.json()).catch(() => null);
  if (!s) return false;
  const first = !ui.scene;
  ui.scene = s;
  drawScene();
  if (first) fit();
  ui.obstaclesJson = null;
  return true;
}

function setConnected(on) {
  ui.connected = on;
  const c = $('conn');
  c.textContent = on ? 'connected' : 'DISCONNECTED — reconnecting…';
  c.className = on ? 'conn' : 'conn down';
  document.body.dataset.connected = on ? 'yes' : 'no';
  if (!on) { const b = $('badge'); b.dataset.mode = 'unknown'; b.textContent = 'offline'; }
}

// EventSource reconnects by itself after a dropped stream; when the service
// is gone altogether (refused, 503) it gives up, so a new one is made.
function connect() {
  const es = new EventSource('api/events');
  ui.events = es;
  let fresh = true;
  es.onmessage = async (ev) => {
    let st;
    try { st = JSON.parse(ev.data); } catch (e) { return; }
    if (fresh) {
      fresh = false;
      // A (re)connection may be a restarted service: its scene, missions and events anew.
      if (!(await loadScene())) { fresh = true; return; }
      if (ui.state && st.t < ui.state.t) { ui.seenEvent = 0; $('events').replaceChildren(); }
      ui.lastMission = null;
      setConnected(true);
    }
    ui.state = st;
    sample(st);
    if (!ui.frame) { ui.frame = true; requestAnimationFrame(render); }
    document.body.dataset.ready = 'yes';
  };
  es.onerror = () => {
    fresh = true;
    setConnected(false);
    if (es.readyState === EventSource.CLOSED) setTimeout(connect, 1000);
  };
}

// ------------------------------------------------------------ commands

async function sendGoal(goal) {
  const body = { goal, via: ui.via.map((v) => [round(v.x), round(v.y)]) };
  const r = await api('POST', 'api/missions', body);
  if (r) { ui.via = []; updateVia(); say(`mission ${r.id} accepted`, true); }
}

// Edits show at once and go to the service one after the other: a second
// edit made before the first one's answer (a quick double delete) builds on
// the first, instead of sending back what the first had just removed.
let obstaclesQueue = Promise.resolve();
let obstaclesSent = 0;
function holdObstacles(list, ms) {
  ui.obstacles = list;
  ui.obstaclesJson = JSON.stringify(list);
  ui.obstaclesHeld = { json: ui.obstaclesJson, until: performance.now() + ms };
  if (ui.selected >= ui.obstacles.length) ui.selected = -1;
  drawVirtual();
}
function sendObstacles(list) {
  const seq = ++obstaclesSent;
  holdObstacles(list, 10000);  // bounded: a service that never answers must not freeze the list
  obstaclesQueue = obstaclesQueue.then(async () => {
    const r = await api('PUT', 'api/obstacles', list);
    if (seq !== obstaclesSent) return;  // a newer edit is on its way
    if (r) {
      holdObstacles(r.obstacles, 2000);
      say(`${r.obstacles.length} virtual obstacles sent`, true);
    } else {
      // Refused: the service's set stands; the next state shows it.
      ui.obstaclesHeld = null;
      ui.obstaclesJson = '';
    }
  });
  return obstaclesQueue;
}

function updateVia() {
  $('btn-send-via').disabled = ui.via.length === 0;
  $('btn-clear-via').disabled = ui.via.length === 0;
  $('pending-via').textContent = ui.via.length ? `${ui.via.length} via points: click the goal (or "Send via goal" to end at the last one)` : '';
  drawMarks(ui.state);
}

async function togglePause() {
  const m = ui.state && ui.state.mode;
  await api('POST', m === 'paused' ? 'api/resume' : 'api/pause');
}

$('btn-pause').onclick = togglePause;
$('btn-cancel').onclick = () => api('POST', 'api/cancel');
$('btn-estop').onclick = () => api('POST', 'api/estop');
$('btn-unlock').onclick = async () => { if (await api('POST', 'api/unlock')) say('unlocked', true); };
$('btn-fit').onclick = () => { ui.userView = false; fit(); };
$('btn-clear-via').onclick = () => { ui.via = []; updateVia(); };
$('btn-send-via').onclick = () => {
  const last = ui.via.pop();
  const phi = ui.state ? ui.state.pose.phi : 0;
  sendGoal({ x: round(last.x), y: round(last.y), phi });
};
$('btn-save').onclick = async () => {
  const r = await api('POST', 'api/scene/save');
  if (r) say(`scene saved to ${r.path}`, true);
};
for (const b of document.querySelectorAll('#toolbar .tool')) {
  b.onclick = () => {
    ui.tool = b.dataset.tool;
    for (const o of document.querySelectorAll('#toolbar .tool')) o.classList.toggle('active', o === b);
    map.setAttribute('class', `tool-${ui.tool}`);
  };
}
map.setAttribute('class', 'tool-goal');

// A focused button would also take the space bar as a click: the key is ours.
document.addEventListener('keyup', (e) => { if (e.key === ' ') e.preventDefault(); });
for (const b of document.querySelectorAll('button')) b.addEventListener('click', () => b.blur());
document.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement) return;
  if (e.key === 'Escape') { e.preventDefault(); api('POST', 'api/estop'); }
  else if (e.key === ' ') { e.preventDefault(); togglePause(); }
  else if ((e.key === 'Delete' || e.key === 'Backspace') && ui.selected >= 0) {
    const list = ui.obstacles.filter((_, i) => i !== ui.selected);
    ui.selected = -1;
    sendObstacles(list);
  }
});

// ------------------------------------------------------------ the map's pointer

// The virtual obstacle under world point p (the last drawn first), or -1. By
// geometry, not by the element under the pointer: the vehicle, its trace or a
// marker drawn over an obstacle must not make a click on it miss.
function hitVirtual(p) {
  const tol = 4 / ui.view.scale;  // a few pixels of slack at the edge
  for (let i = ui.obstacles.length - 1; i >= 0; --i) {
    const o = ui.obstacles[i];
    if (o.type === 'circle') {
      if (Math.hypot(p.x - o.x, p.y - o.y) <= o.r + tol) return i;
    } else if (o.points && insidePolygon(p, o.points)) {
      return i;
    }
  }
  return -1;
}

function insidePolygon(p, pts) {
  let inside = false;
  for (let i = 0, j = pts.length - 1; i < pts.length; j = i++) {
    const [xi, yi] = pts[i], [xj, yj] = pts[j];
    if ((yi > p.y) !== (yj > p.y) && p.x < ((xj - xi) * (p.y - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

function moved(o, dx, dy) {
  if (o.type === 'circle') return { ...o, x: round(o.x + dx), y: round(o.y + dy) };
  return { ...o, points: o.points.map((p) => [round(p[0] + dx), round(p[1] + dy)]) };
}

map.addEventListener('contextmenu', (e) => e.preventDefault());
map.addEventListener('wheel', (e) => {
  e.preventDefault();
  const r = map.getBoundingClientRect();
  const f = Math.exp(-e.deltaY * 0.0015);
  const v = ui.view;
  const mx = e.clientX - r.left, my = e.clientY - r.top;
  v.tx = mx - (mx - v.tx) * f;
  v.ty = my - (my - v.ty) * f;
  v.scale *= f;
  ui.userView = true;
  applyView();
}, { passive: false });

map.addEventListener('pointerdown', (e) => {
  if (!ui.scene) return;
  map.setPointerCapture(e.pointerId);
  const p = toWorld(e.clientX, e.clientY);
  if (e.button === 1 || e.button === 2 || e.ctrlKey) {
    ui.draft = { kind: 'pan', x: e.clientX, y: e.clientY, tx: ui.view.tx, ty: ui.view.ty };
    return;
  }
  if (e.button !== 0) return;
  const hit = hitVirtual(p);
  if (ui.tool === 'delete') {
    if (hit >= 0) sendObstacles(ui.obstacles.filter((_, i) => i !== hit));
    return;
  }
  if (ui.tool === 'move') {
    ui.selected = hit;
    if (hit >= 0) ui.draft = { kind: 'move', index: hit, a: p, preview: ui.obstacles.slice() };
    drawVirtual();
    return;
  }
  if (ui.tool === 'goal') {
    ui.draft = { kind: 'goal', a: p, b: p, sx: e.clientX, sy: e.clientY, phi: ui.state ? ui.state.pose.phi : 0, shift: e.shiftKey };
  } else {
    ui.draft = { kind: ui.tool, a: p, b: p };
  }
  drawDraft();
});

map.addEventListener('pointermove', (e) => {
  const p = toWorld(e.clientX, e.clientY);
  $('cursor').textContent = `x ${fmt(p.x)}  y ${fmt(p.y)} mm`;
  const d = ui.draft;
  if (!d) return;
  if (d.kind === 'pan') {
    ui.view.tx = d.tx + e.clientX - d.x;
    ui.view.ty = d.ty + e.clientY - d.y;
    ui.userView = true;
    applyView();
    return;
  }
  d.b = p;
  if (d.kind === 'goal') {
    // A drag of more than a few pixels sets the heading; a click keeps the current one.
    if (Math.hypot(e.clientX - d.sx, e.clientY - d.sy) > 8) d.phi = Math.atan2(p.y - d.a.y, p.x - d.a.x);
  } else if (d.kind === 'move') {
    d.preview = ui.obstacles.slice();
    d.preview[d.index] = moved(ui.obstacles[d.index], p.x - d.a.x, p.y - d.a.y);
    drawVirtual();
    return;
  }
  drawDraft();
});

map.addEventListener('pointerup', (e) => {
  const d = ui.draft;
  ui.draft = null;
  drawDraft();
  if (!d || d.kind === 'pan') return;
  if (d.kind === 'goal') {
    if (d.shift || e.shiftKey) { ui.via.push(d.a); updateVia(); return; }
    sendGoal({ x: round(d.a.x), y: round(d.a.y), phi: Number(d.phi.toFixed(4)) });
  } else if (d.kind === 'move') {
    const p = toWorld(e.clientX, e.clientY);
    const list = ui.obstacles.slice();
    list[d.index] = moved(ui.obstacles[d.index], p.x - d.a.x, p.y - d.a.y);
    sendObstacles(list);
  } else {
    const o = draftObstacle(d);
    if (o) sendObstacles([...ui.obstacles, o]);
  }
});

// The map's size changes with the window and the alarm banner: fit again
// unless the operator zoomed or panned (then keep the view).
new ResizeObserver(() => { if (!ui.scene) return; if (ui.userView) applyView(); else fit(); }).observe(map);

setConnected(false);
$('conn').textContent = 'connecting…';
applyView();
connect();
