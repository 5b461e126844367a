// pitwall-view's page: draws the track, karts, plans, leaderboard and events
// from the live stream (server-sent events on /api/stream) or a replay
// (/api/replay, played here with play, pause, seek and speed), and sends a
// human driver's keys and gamepad to /api/input. No library.
'use strict';

const TEAM_COLOURS = ['#3b82f6', '#ef4444', '#22c55e', '#f59e0b', '#a855f7', '#14b8a6', '#ec4899', '#eab308'];
const SHOWN_EVENTS = new Set(['LAP', 'COLLISION', 'ILLEGAL_LANE_CHANGE', 'TRACK_LIMIT', 'FINISH', 'DNF',
  'CONTROL_REJECTED', 'CLAIM_REFUSED']);
const MAX_EVENT_ROWS = 300;
const num = (v) => Number(v ?? 0);
const $ = (id) => document.getElementById(id);

// ---- the race's data, shared by live and replay --------------------------
const view = {
  source: null,        // 'live' | 'replay'
  race: null,          // {source, drive, config}
  track: null,         // TrackInfo
  state: null,         // latest WorldState shown
  plans: new Map(),    // kart -> Plan
  results: null,
  counts: new Map(),   // kart -> {coll, lane, wall}
  eventRows: [],
  fps: 0,
  frames: 0,          // animation frames drawn
  states: 0,          // states shown
  dirty: true,
};
window.pitwallView = view;  // for the browser test and the benchmark

function kartConfig(id) {
  return view.race?.config.karts.find((k) => k.id === id);
}
function kartName(id) { return kartConfig(id)?.name ?? `#${id}`; }
function teamColour(team) { return TEAM_COLOURS[(Math.max(1, team) - 1) % TEAM_COLOURS.length]; }

function resetCounts() {
  view.counts = new Map();
  view.eventRows = [];
  $('events').replaceChildren();
}
function countsOf(id) {
  if (!view.counts.has(id)) view.counts.set(id, { coll: 0, lane: 0, wall: 0 });
  return view.counts.get(id);
}

function describeEvent(e) {
  const who = kartName(num(e.kart));
  switch (e.kind) {
    case 'LAP': return [`${who} completed lap ${num(e.lap)}`, ''];
    case 'COLLISION': return [`${who} collided with ${kartName(num(e.other))} (at fault)`, 'bad'];
    case 'ILLEGAL_LANE_CHANGE': return [`${who}: illegal lane change (${num(e.count)} on this straight)`, 'bad'];
    case 'TRACK_LIMIT': return [`${who} touched a wall`, 'bad'];
    case 'FINISH': return [`${who} finished P${num(e.position)}`, 'good'];
    case 'DNF': return [`${who} did not finish`, 'bad'];
    case 'CONTROL_REJECTED': return [`control of ${who} rejected: ${e.detail ?? ''}`, 'bad'];
    case 'CLAIM_REFUSED': return [`claim of ${who} refused: ${e.detail ?? ''}`, 'bad'];
    default: return [`${e.kind} ${who}`, ''];
  }
}

function addEvent(e) {
  const kart = num(e.kart);
  if (e.kind === 'COLLISION') countsOf(kart).coll++;
  if (e.kind === 'ILLEGAL_LANE_CHANGE') countsOf(kart).lane++;
  if (e.kind === 'TRACK_LIMIT') countsOf(kart).wall++;
  if (!SHOWN_EVENTS.has(e.kind)) return;
  const [text, cls] = describeEvent(e);
  const li = document.createElement('li');
  li.textContent = `${num(e.time).toFixed(2)} s  ${text}`;
  if (cls) li.className = cls;
  const list = $('events');
  list.prepend(li);
  view.eventRows.push(e);
  while (list.childElementCount > MAX_EVENT_ROWS) list.lastElementChild.remove();
}

// ---- leaderboard -----------------------------------------------------------
function liveRows(state) {
  const karts = [...state.karts];
  const nCp = view.track?.checkpoints.length ?? 1;
  const length = view.track?.length ?? 1;
  const progress = (k) => num(k.passed) * 1e6 + num(k.lap) * length + num(k.s);
  karts.sort((a, b) => (b.finished === true) - (a.finished === true) ||
    (a.finished ? num(a.finish_time) - num(b.finish_time) : 0) ||
    (a.dnf === true) - (b.dnf === true) || progress(b) - progress(a));
  const leader = karts[0];
  const points = view.race?.config.rules?.points ?? [];
  let finishers = 0;
  return karts.map((k, i) => {
    const id = num(k.kart);
    const c = countsOf(id);
    let gap = '';
    if (i > 0 && k.finished && leader.finished) gap = `+${(num(k.finish_time) - num(leader.finish_time)).toFixed(2)}`;
    else if (i > 0 && !k.dnf) {
      const behind = num(leader.passed) - num(k.passed);
      const cp = num(k.checkpoint);
      const mine = k.checkpoint_times?.[cp], theirs = leader.checkpoint_times?.[cp];
      if (behind >= nCp) gap = `+${Math.floor(behind / nCp)} lap`;
      else if (mine >= 0 && theirs >= 0) gap = `+${(mine - theirs).toFixed(2)}`;
    }
    const pos = k.finished ? ++finishers : 0;
    return {
      kart: id, team: num(k.team), name: kartName(id), position: k.dnf ? 'DNF' : String(i + 1),
      laps: num(k.lap), gap, points: pos ? (points[pos - 1] ?? 0) : 0, coll: c.coll, lane: c.lane, wall: c.wall,
    };
  });
}

function resultRows(results) {
  const winner = results.karts.find((k) => k.finished);
  return results.karts.map((k) => ({
    kart: num(k.kart), team: num(k.team), name: k.name, position: k.finished ? String(num(k.position)) : 'DNF',
    laps: num(k.laps),
    gap: k.finished && winner && k !== winner ? `+${(num(k.finish_time) - num(winner.finish_time)).toFixed(2)}` : '',
    points: num(k.points), coll: num(k.collisions_at_fault), lane: num(k.illegal_lane_changes),
    wall: num(k.track_limits),
  }));
}

function renderBoard() {
  const final = view.results && (view.source === 'live' || atEnd());
  const rows = final ? resultRows(view.results) : view.state ? liveRows(view.state) : [];
  $('board-note').textContent = final ? '(final: results)' : '';
  const laps = view.race?.config.laps ?? 0;
  const body = $('board').tBodies[0];
  body.replaceChildren(...rows.map((r) => {
    const tr = document.createElement('tr');
    tr.dataset.kart = r.kart;
    const cells = [r.position, r.name, r.team, `${Math.min(r.laps, laps)}/${laps}`, r.gap,
      Number(r.points).toFixed(1), r.coll, r.lane, r.wall];
    cells.forEach((v, i) => {
      const td = document.createElement('td');
      if (i === 1) {
        const sw = document.createElement('span');
        sw.className = 'swatch';
        sw.style.background = teamColour(r.team);
        td.append(sw);
      }
      td.append(String(v));
      tr.append(td);
    });
    return tr;
  }));
  const teams = new Map();
  rows.forEach((r) => teams.set(r.team, (teams.get(r.team) ?? 0) + Number(r.points)));
  $('teams').textContent = 'team points: ' + [...teams].sort((a, b) => b[1] - a[1])
    .map(([t, p]) => `team ${t} ${p.toFixed(1)}`).join('   ');
}

// ---- drawing ---------------------------------------------------------------
const canvas = $('track');
const ctx = canvas.getContext('2d');
let layer = null;  // the static track, drawn once per size
let fit = { scale: 1, ox: 0, oy: 0 };

function toScreen(x, y) { return [fit.ox + x * fit.scale, fit.oy - y * fit.scale]; }

function resize() {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  canvas.width = Math.max(1, Math.round(w * dpr));
  canvas.height = Math.max(1, Math.round(h * dpr));
  layer = null;
  view.dirty = true;
}

function computeFit() {
  const pts = [...view.track.left_wall, ...view.track.right_wall];
  const xs = pts.map((p) => num(p.x)), ys = pts.map((p) => num(p.y));
  const minX = Math.min(...xs), maxX = Math.max(...xs), minY = Math.min(...ys), maxY = Math.max(...ys);
  const m = 30;
  const scale = Math.min((canvas.width - 2 * m) / (maxX - minX || 1), (canvas.height - 2 * m) / (maxY - minY || 1));
  fit = { scale, ox: (canvas.width - scale * (maxX + minX)) / 2, oy: (canvas.height + scale * (maxY + minY)) / 2 };
}

function path(g, points, close) {
  g.beginPath();
  points.forEach((p, i) => {
    const [x, y] = toScreen(num(p.x), num(p.y));
    if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
  });
  if (close) g.closePath();
}

// Points at a lateral offset from the centre line (normals from neighbours).
function offsetLine(centre, offset) {
  const n = centre.length;
  return centre.map((p, i) => {
    const a = centre[(i - 1 + n) % n], b = centre[(i + 1) % n];
    const dx = num(b.x) - num(a.x), dy = num(b.y) - num(a.y), len = Math.hypot(dx, dy) || 1;
    return { x: num(p.x) - (dy / len) * offset, y: num(p.y) + (dx / len) * offset };
  });
}

function drawLayer() {
  computeFit();
  layer = document.createElement('canvas');
  layer.width = canvas.width;
  layer.height = canvas.height;
  const g = layer.getContext('2d');
  const t = view.track;
  g.fillStyle = '#14161a';
  g.fillRect(0, 0, layer.width, layer.height);
  path(g, t.left_wall, true);
  path(g, [...t.right_wall].reverse(), true);
  g.fillStyle = '#2b2f36';
  g.fill('evenodd');
  g.lineWidth = 2;
  g.strokeStyle = '#d0d0d0';
  path(g, t.left_wall, true); g.stroke();
  path(g, t.right_wall, true); g.stroke();
  g.setLineDash([4, 6]);
  g.lineWidth = 1;
  g.strokeStyle = '#59606b';
  for (const o of t.lane_offsets ?? [0]) { path(g, offsetLine(t.centre, num(o)), true); g.stroke(); }
  g.setLineDash([]);
  const line = t.racing_line?.stations ?? [];
  if (line.length) {
    g.strokeStyle = 'rgba(250, 204, 21, 0.55)';
    g.lineWidth = 1.5;
    path(g, line, true); g.stroke();
  }
  const half = num(t.width) / 2;
  g.font = `${Math.max(10, Math.round(fit.scale * 1.6))}px system-ui`;
  g.fillStyle = '#9aa3ad';
  for (const c of t.checkpoints) {
    const nx = -Math.sin(num(c.heading)), ny = Math.cos(num(c.heading));
    const [x1, y1] = toScreen(num(c.x) + nx * half, num(c.y) + ny * half);
    const [x2, y2] = toScreen(num(c.x) - nx * half, num(c.y) - ny * half);
    g.strokeStyle = num(c.index) === 0 ? '#ffffff' : '#6b7280';
    g.lineWidth = num(c.index) === 0 ? 3 : 1;
    g.beginPath(); g.moveTo(x1, y1); g.lineTo(x2, y2); g.stroke();
    const [lx, ly] = toScreen(num(c.x) + nx * (half + 1.8), num(c.y) + ny * (half + 1.8));
    g.fillText(String(num(c.index)), lx - 4, ly + 4);
  }
}

function drawPlans() {
  for (const [kart, plan] of view.plans) {
    const team = kartConfig(kart)?.team ?? 1;
    const wps = plan.waypoints ?? [];
    if (!wps.length) continue;
    ctx.strokeStyle = teamColour(team);
    ctx.fillStyle = teamColour(team);
    ctx.globalAlpha = 0.6;
    ctx.lineWidth = 1.5;
    ctx.setLineDash([3, 3]);
    path(ctx, wps, false);
    ctx.stroke();
    ctx.setLineDash([]);
    for (const w of wps) {
      const [x, y] = toScreen(num(w.x), num(w.y));
      ctx.beginPath(); ctx.arc(x, y, 3, 0, 2 * Math.PI); ctx.fill();
    }
    ctx.globalAlpha = 1;
  }
}

function drawKarts() {
  const phys = view.race?.config.physics ?? {};
  const len = num(phys.length ?? 2) * fit.scale, wid = num(phys.width ?? 0.9) * fit.scale;
  const driven = new Set(view.race?.drive ?? []);
  ctx.font = `${Math.max(11, Math.round(fit.scale * 1.4))}px system-ui`;
  for (const k of view.state?.karts ?? []) {
    const [x, y] = toScreen(num(k.x), num(k.y));
    ctx.save();
    ctx.translate(x, y);
    ctx.rotate(-num(k.heading));
    ctx.fillStyle = teamColour(num(k.team));
    ctx.fillRect(-len / 2, -wid / 2, len, wid);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(len / 2 - len * 0.2, -wid / 2, len * 0.2, wid);
    ctx.restore();
    const name = kartName(num(k.kart)) + (driven.has(num(k.kart)) ? ' (you)' : '');
    ctx.fillStyle = '#f5f5f5';
    ctx.fillText(name, x + len * 0.6, y - wid);
  }
}

function draw(now) {
  requestAnimationFrame(draw);
  if (view.source === 'replay') replayTick(now);
  pollGamepad();
  countFrame(now);
  if (!view.track) return;
  if (!layer) drawLayer();
  ctx.drawImage(layer, 0, 0);
  drawPlans();
  drawKarts();
  if (view.dirty && now - lastBoard >= 200) {  // the table at 5 Hz at most: cheap frames
    renderBoard();
    view.dirty = false;
    lastBoard = now;
  }
}

let lastBoard = -1e9;
let fpsWindow = { start: 0, frames: 0 };
function countFrame(now) {
  view.frames++;
  fpsWindow.frames++;
  if (now - fpsWindow.start >= 1000) {
    view.fps = (fpsWindow.frames * 1000) / (now - fpsWindow.start);
    fpsWindow = { start: now, frames: 0 };
    $('fps').textContent = `${view.fps.toFixed(0)} fps`;
  }
}

function showState(state) {
  view.state = state;
  view.states++;
  view.dirty = true;
  $('clock').textContent = `${num(state.time).toFixed(2)} s`;
  const phase = { PHASE_RUNNING: 'racing', PHASE_FINISHED: 'finished' }[state.phase] ?? 'waiting for karts';
  $('status').textContent = `${view.source}: ${phase}`;
}

function setRace(race) {
  view.race = race;
  $('title').textContent = race.config.name ?? 'pitwall';
  document.title = `pitwall — ${race.config.name ?? 'race'}`;
  setupDrive(race.drive ?? []);
  view.dirty = true;
}

// ---- live --------------------------------------------------------------
function startLive() {
  const es = new EventSource('/api/stream');
  const on = (name, fn) => es.addEventListener(name, (m) => fn(JSON.parse(m.data)));
  on('race', (r) => { resetCounts(); setRace(r); });
  on('track', (t) => { view.track = t; layer = null; });
  on('state', showState);
  on('plan', (p) => { view.plans.set(num(p.kart), p); });
  on('event', (e) => { addEvent(e); view.dirty = true; });
  on('results', (r) => { view.results = r; view.dirty = true; });
  es.onerror = () => { $('status').textContent = 'live: connection lost, retrying…'; };
}

// ---- replay ------------------------------------------------------------
const replay = { states: [], plans: [], index: -1, time: 0, playing: false, speed: 1, last: null };

function atEnd() { return view.source !== 'replay' || replay.index >= replay.states.length - 1; }

async function startReplay() {
  const doc = await (await fetch('/api/replay')).json();
  setRace(doc.race);
  view.track = doc.track;
  view.results = doc.results;
  replay.states = doc.states;
  replay.plans = doc.plans.map((p) => ({ ...p, effective: num(p.effective_tick) }))
    .sort((a, b) => a.effective - b.effective);
  const end = num(replay.states.at(-1)?.time);
  $('seek').max = String(end);
  $('replay-controls').hidden = false;
  $('play').onclick = () => setPlaying(!replay.playing);
  $('speed').onchange = (e) => { replay.speed = Number(e.target.value); };
  $('seek').oninput = (e) => seek(Number(e.target.value));
  seek(0);
}

function setPlaying(on) {
  replay.playing = on;
  replay.last = null;
  $('play').textContent = on ? 'Pause' : 'Play';
}

// Index of the last state at or before time t (binary search).
function stateIndexAt(t) {
  let lo = 0, hi = replay.states.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (num(replay.states[mid].time) <= t) lo = mid; else hi = mid - 1;
  }
  return lo;
}

function showIndex(i) {
  if (i < replay.index) {  // backwards: rebuild the events from the start
    resetCounts();
    replay.index = -1;
  }
  for (let j = replay.index + 1; j <= i; j++) (replay.states[j].events ?? []).forEach(addEvent);
  replay.index = i;
  const state = replay.states[i];
  const tick = num(state.tick);
  view.plans = new Map();
  for (const p of replay.plans) {
    if (p.effective > tick) break;
    view.plans.set(num(p.kart), p);
  }
  for (const k of state.karts) if (k.finished || k.dnf) view.plans.delete(num(k.kart));
  showState(state);
  $('seek').value = String(replay.time);
}

function seek(t) {
  replay.time = Math.max(0, Math.min(t, Number($('seek').max)));
  showIndex(stateIndexAt(replay.time));
}

function replayTick(now) {
  if (!replay.playing) return;
  if (replay.last !== null) seek(replay.time + ((now - replay.last) / 1000) * replay.speed);
  replay.last = now;
  if (replay.index >= replay.states.length - 1) setPlaying(false);
}

// ---- human driver ----------------------------------------------------------
const KEYS = { ArrowUp: 'u', KeyW: 'u', ArrowDown: 'd', KeyS: 'd', ArrowLeft: 'l', KeyA: 'l', ArrowRight: 'r', KeyD: 'r' };
const drive = { kart: null, held: new Set(), pad: null, sent: '', lastSent: 0 };

function setupDrive(ids) {
  if (!ids.length || drive.kart !== null) return;
  drive.kart = ids[0];
  $('drive').hidden = false;
  $('drive-name').textContent = kartName(drive.kart);
  window.addEventListener('keydown', (e) => {
    if (!(e.code in KEYS)) return;
    e.preventDefault();
    drive.held.add(KEYS[e.code]);
    sendInput(true);
  });
  window.addEventListener('keyup', (e) => {
    if (!(e.code in KEYS)) return;
    e.preventDefault();
    drive.held.delete(KEYS[e.code]);
    sendInput(true);
  });
  window.addEventListener('blur', () => { drive.held.clear(); sendInput(true); });
  setInterval(() => sendInput(false), 100);  // the driver releases keys after 0.5 s of silence
}

function pollGamepad() {
  if (drive.kart === null || !navigator.getGamepads) return;
  const pad = [...navigator.getGamepads()].find((p) => p && p.connected);
  if (!pad) { drive.pad = null; return; }
  const b = (i) => pad.buttons[i]?.value ?? 0;
  const throttle = pad.mapping === 'standard' && (b(7) || b(6)) ? b(7) - b(6) : -(pad.axes[3] ?? 0);
  drive.pad = { throttle: Math.max(-1, Math.min(1, throttle)), steer: Math.max(-1, Math.min(1, -(pad.axes[0] ?? 0))) };
  $('pad').textContent = `Gamepad: ${pad.id}`;
  sendInput(false);
}

function inputQuery() {
  let q = `kart=${drive.kart}&keys=${[...drive.held].sort().join('')}`;
  if (drive.pad) q += `&pad_throttle=${drive.pad.throttle.toFixed(3)}&pad_steer=${drive.pad.steer.toFixed(3)}`;
  return q;
}

function sendInput(changed) {
  if (drive.kart === null) return;
  const q = inputQuery();
  const now = performance.now();
  if (!changed && q === drive.sent && now - drive.lastSent < 100) return;
  drive.sent = q;
  drive.lastSent = now;
  fetch(`/api/input?${q}`, { method: 'POST' }).catch(() => {});
}

// ---- start -----------------------------------------------------------------
window.addEventListener('resize', resize);
resize();
fetch('/api/info').then((r) => r.json()).then((info) => {
  view.source = info.source;
  if (info.source === 'replay') startReplay(); else startLive();
  requestAnimationFrame(draw);
});
