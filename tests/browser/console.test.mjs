// The operator console in a real headless browser (Debian's chromium, driven
// by playwright-core; no browser download), against `mecanum serve --sim` on
// loopback at 20x real time. Outcomes are checked on the simulated vehicle's
// true pose (/api/state "truth"), not on what the page claims.
// Usage: node console.test.mjs --bin build/bin/mecanum --scene scenes/demo-hall.yaml --out DIR
import { spawn, spawnSync } from 'node:child_process';
import { mkdirSync, readFileSync, rmSync } from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []));
const BIN = args.bin, SCENE = args.scene, OUT = args.out;
const CHROMIUM = args.chromium || '/usr/bin/chromium';
mkdirSync(OUT, { recursive: true });
const t0 = Date.now();
const results = [];
let server = null, browser = null, port = 0;

function log(...a) { console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s]`, ...a); }
function check(name, ok, detail = '') {
  results.push({ name, ok });
  console.log(`${ok ? 'PASS' : 'FAIL'} ${name}${detail ? `: ${detail}` : ''}`);
  return ok;
}

// Starts the service; resolves with its port once it printed its console URL
// (the readiness signal: it prints only after the vehicle was found).
function startServer(listenPort, tag) {
  return new Promise((resolve, reject) => {
    const p = spawn(BIN, ['serve', '--scene', SCENE, '--sim', '--speed', '20', '--listen', `127.0.0.1:${listenPort}`,
      '--report', path.join(OUT, `report-${tag}`), '--scene-out', path.join(OUT, 'saved-scene.yaml')],
    { stdio: ['ignore', 'pipe', 'pipe'] });
    let text = '';
    const timer = setTimeout(() => reject(new Error(`serve did not start within 15 s:\n${text}`)), 15000);
    p.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/console\s+http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) { clearTimeout(timer); resolve({ proc: p, port: Number(m[1]) }); }
    });
    p.stderr.on('data', (d) => { text += d; });
    p.on('exit', (c) => { clearTimeout(timer); reject(new Error(`serve exited ${c}:\n${text}`)); });
  });
}
function stopServer(s) {
  return new Promise((resolve) => {
    if (!s || s.proc.exitCode !== null) return resolve();
    const kill = setTimeout(() => s.proc.kill('SIGKILL'), 10000);
    s.proc.removeAllListeners('exit');
    s.proc.on('exit', () => { clearTimeout(kill); resolve(); });
    s.proc.kill('SIGTERM');
  });
}

const api = async (p) => (await fetch(`http://127.0.0.1:${port}${p}`)).json();
// Polls until pred(state) or the wall-clock limit; also records every true pose seen.
const truthLog = [];
async function waitState(pred, ms, what) {
  const end = Date.now() + ms;
  for (;;) {
    const s = await api('/api/state');
    if (s.truth) truthLog.push({ t: s.t, ...s.truth });
    if (pred(s)) return s;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what} (mode ${s.mode}, t ${s.t})`);
    await new Promise((r) => setTimeout(r, 5));
  }
}

// Distance from a point to an axis-aligned rectangle (0 inside).
function rectDistance(p, r) {
  const dx = Math.max(r.x0 - p.x, 0, p.x - r.x1), dy = Math.max(r.y0 - p.y, 0, p.y - r.y1);
  return Math.hypot(dx, dy);
}

async function clickWorld(page, x, y) {
  const c = await page.evaluate(([x, y]) => window.mecanum.toClient(x, y), [x, y]);
  await page.mouse.click(c.x, c.y);
}
async function dragWorld(page, a, b) {
  const ca = await page.evaluate(([x, y]) => window.mecanum.toClient(x, y), a);
  const cb = await page.evaluate(([x, y]) => window.mecanum.toClient(x, y), b);
  await page.mouse.move(ca.x, ca.y);
  await page.mouse.down();
  await page.mouse.move((ca.x + cb.x) / 2, (ca.y + cb.y) / 2);
  await page.mouse.move(cb.x, cb.y);
  await page.mouse.up();
}

// The message line's text once it shows something new (every refusal must be said there).
async function nextMessage(page, action) {
  await page.evaluate(() => { const m = document.getElementById('message'); m.hidden = true; m.textContent = ''; });
  await action();
  await page.waitForSelector('#message:not([hidden])', { timeout: 3000 });
  return page.textContent('#message');
}
// A scene file loads when `mecanum plan` accepts it (exit 2 = invalid input).
function sceneLoads(file) {
  const r = spawnSync(BIN, ['plan', '--scene', file], { encoding: 'utf8', timeout: 20000 });
  return { ok: r.status !== 2 && r.status !== null, detail: `plan exit ${r.status} ${(r.stderr || '').slice(0, 120)}` };
}
const obstacles = async () => (await api('/api/obstacles')).obstacles;
// Distance from a point to a polyline [[x, y], ...].
function polylineDistance(p, line) {
  let d = Infinity;
  for (let i = 1; i < line.length; ++i) {
    const [ax, ay] = line[i - 1], [bx, by] = line[i];
    const vx = bx - ax, vy = by - ay, L = vx * vx + vy * vy;
    const u = L > 0 ? Math.max(0, Math.min(1, ((p.x - ax) * vx + (p.y - ay) * vy) / L)) : 0;
    d = Math.min(d, Math.hypot(p.x - ax - u * vx, p.y - ay - u * vy));
  }
  return d;
}

async function main() {
  server = await startServer(0, 'first');
  port = server.port;
  log(`service on port ${port}`);
  const userDir = path.join(OUT, 'chromium-profile');
  rmSync(userDir, { recursive: true, force: true });
  // A fresh profile (--user-data-dir) each run: playwright passes it for a persistent context.
  browser = await chromium.launchPersistentContext(userDir, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1400, height: 860 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const page = browser.pages()[0] || await browser.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  page.setDefaultTimeout(10000);

  // 1. Loads without console errors, connected, showing the live state.
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.waitForSelector('body[data-ready="yes"][data-connected="yes"]');
  await page.waitForFunction(() => document.getElementById('badge').textContent === 'idle');
  check('loads without console errors', consoleErrors.length === 0, consoleErrors.join(' | '));
  await page.screenshot({ path: path.join(OUT, '1-loaded.png') });

  // 2. The vehicle is drawn where /api/state says (its outline's centre on screen).
  const st = await api('/api/state');
  await page.waitForTimeout(100);  // one event later: the page has drawn the newest state
  const where = await page.evaluate(() => {
    const r = document.getElementById('vehicle-outline').getBoundingClientRect();
    const t = document.getElementById('truth-outline').getBoundingClientRect();
    return { vx: r.x + r.width / 2, vy: r.y + r.height / 2, tx: t.x + t.width / 2, ty: t.y + t.height / 2 };
  });
  const exp = await page.evaluate(([x, y]) => window.mecanum.toClient(x, y), [st.pose.x, st.pose.y]);
  const expT = await page.evaluate(([x, y]) => window.mecanum.toClient(x, y), [st.truth.x, st.truth.y]);
  const dv = Math.hypot(where.vx - exp.x, where.vy - exp.y), dt = Math.hypot(where.tx - expT.x, where.ty - expT.y);
  check('vehicle drawn where /api/state says', dv < 2 && dt < 2, `estimate ${dv.toFixed(2)} px, truth ${dt.toFixed(2)} px off`);

  // Zoom (wheel) and pan (right-drag) change the view and the scale bar; Fit restores it.
  const bar0 = await page.textContent('#scale-text');
  const box = await page.locator('#map').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.wheel(0, -600);
  await page.waitForFunction((b) => document.getElementById('scale-text').textContent !== b, bar0);
  const zoomed = await page.evaluate(() => window.mecanum.view.scale);
  await page.mouse.down({ button: 'right' });
  await page.mouse.move(box.x + box.width / 2 + 100, box.y + box.height / 2);
  await page.mouse.up({ button: 'right' });
  await page.click('#btn-fit');
  const fitted = await page.evaluate(() => window.mecanum.view.scale);
  check('zoom, pan and fit', zoomed > fitted * 1.5 && (await page.textContent('#scale-text')) === bar0,
    `scale bar ${bar0} -> zoomed ${(zoomed / fitted).toFixed(2)}x -> fit ${bar0}`);

  // 3. A click on the map starts a mission the simulated vehicle drives to the goal.
  const goal = { x: -1600, y: 1100 };
  await clickWorld(page, goal.x, goal.y);
  const started = await waitState((s) => s.mission && s.mission.status === 'active', 5000, 'mission start');
  check('click starts a mission to the clicked point',
    Math.abs(started.mission.goal.x - goal.x) < 15 && Math.abs(started.mission.goal.y - goal.y) < 15,
    `goal (${started.mission.goal.x}, ${started.mission.goal.y})`);
  // The sonar layer while driving: one cone per sonar of /api/state, its apex where the state
  // puts the sensor and its class the state's status (the service's own statuses, whatever they are).
  const drive = await waitState((s) => s.mode === 'moving' && s.speed > 50, 5000, 'driving');
  await page.waitForTimeout(100);
  // Read in one go with the state the page drew (the service runs at 20x: a state fetched
  // separately is already elsewhere); the service's /api/state names the same sonars.
  const drawnSonars = await page.evaluate(() => {
    window.mecanum.render();
    const st = window.mecanum.state;
    return { state: st.sonars || [], fields: st.fields || {},
      drawnFields: Object.fromEntries([...document.querySelectorAll('#layer-fields polygon')].map((e) => [e.dataset.field, e.getAttribute('points')])),
      cones: [...document.querySelectorAll('#layer-sonars path.sonar')].map((e) => ({
        address: Number(e.dataset.address), status: e.dataset.status, d: e.getAttribute('d') })) };
  });
  const cones = drawnSonars.cones;
  const sonarsNow = await api('/api/state');
  const apexOk = cones.length === drawnSonars.state.length && cones.every((c) => {
    const s = drawnSonars.state.find((x) => x.address === c.address);
    const [, x, y] = c.d.match(/^M (\S+) (\S+)/);
    return s && s.status === c.status && Math.hypot(Number(x) - s.pose.x, Number(y) - s.pose.y) < 0.5;
  }) && sonarsNow.sonars.map((x) => x.address).join() === drawnSonars.state.map((x) => x.address).join();
  check('sonar cones drawn from /api/state while driving', (sonarsNow.sonars || []).length === 4 && apexOk,
    `${cones.length} cones (${cones.map((c) => `0x${c.address.toString(16)} ${c.status}`).join(', ')}), speed ${drive.speed.toFixed(0)} mm/s`);
  // The simulated sonar bus answers (scene default: the kit's four sonars), so the service
  // protects the drive: its protective and warning fields are drawn as it reports them.
  const f = drawnSonars.fields, df = drawnSonars.drawnFields;
  const samePoly = (poly, attr) => poly && poly.length >= 3 && attr === poly.map((p) => `${p[0]},${p[1]}`).join(' ');
  check('protective and warning fields drawn from /api/state while driving',
    samePoly(f.protective, df.protective) && samePoly(f.warning, df.warning) && cones.every((c) => c.status !== 'dead'),
    `protective ${(f.protective || []).length} points, warning ${(f.warning || []).length} points; sonars ${cones.map((c) => c.status).join(', ')}`);
  await page.screenshot({ path: path.join(OUT, '2a-sonars-driving.png') });
  const done = await waitState((s) => s.mission && s.mission.ended_t !== null, 20000, 'mission end');
  const err = Math.hypot(done.truth.x - done.mission.goal.x, done.truth.y - done.mission.goal.y);
  check('vehicle reaches the clicked goal', done.mission.status === 'reached' && err <= 5,
    `${done.mission.end_reason}, true position error ${err.toFixed(2)} mm`);
  await page.waitForFunction(() => document.querySelector('#missions li.reached') !== null);
  await page.screenshot({ path: path.join(OUT, '2-reached.png') });

  // 4. An obstacle drawn across the path: the service replans around it and
  //    the true vehicle never enters it.
  // Press and drag sets the goal's heading (here straight up: pi/2).
  await dragWorld(page, [1500, -1100], [1500, -800]);
  const moving = await waitState((s) => s.mode === 'moving' && s.trajectory.length > 10, 5000, 'moving');
  const id = moving.mission.id;
  check('drag sets the goal heading', Math.abs(moving.mission.goal.phi - Math.PI / 2) < 0.02,
    `phi ${moving.mission.goal.phi.toFixed(4)}`);
  // Across the trajectory about 70 % along, away from the vehicle and the goal.
  const tr = moving.trajectory;
  const k = Math.floor(tr.length * 0.7);
  const c = { x: tr[k][0], y: tr[k][1] };
  const dir = Math.atan2(tr[k + 1][1] - tr[k - 1][1], tr[k + 1][0] - tr[k - 1][0]);
  const half = Math.abs(Math.cos(dir)) > Math.abs(Math.sin(dir)) ? { w: 60, h: 250 } : { w: 250, h: 60 };
  const rect = { x0: c.x - half.w, x1: c.x + half.w, y0: c.y - half.h, y1: c.y + half.h };
  await page.click('button[data-tool="rect"]');
  await dragWorld(page, [rect.x0, rect.y0], [rect.x1, rect.y1]);
  const blocked = await waitState((s) => s.virtual_obstacles.length === 1, 3000, 'obstacle');
  const v = blocked.virtual_obstacles[0].points;
  const drawn = { x0: Math.min(...v.map((p) => p[0])), x1: Math.max(...v.map((p) => p[0])), y0: Math.min(...v.map((p) => p[1])), y1: Math.max(...v.map((p) => p[1])) };
  // The old trajectory did run into it (through the vehicle's outline).
  const before = Math.min(...tr.map((p) => rectDistance({ x: p[0], y: p[1] }, drawn)));
  // The replan is counted when it is requested; until its plan is taken up (a
  // handover ahead) /api/state still shows the old trajectory. So: wait until the
  // trajectory shown clears the obstacle (a replan counted earlier in the mission,
  // e.g. the new goal taken while the last mission's stop ran out, is no proof).
  const radius = (await api('/api/scene')).vehicle_radius;
  const trajClearance = (s) => Math.min(...s.trajectory.map((p) => rectDistance({ x: p[0], y: p[1] }, drawn))) - radius;
  const replanned = await waitState((s) => s.mission && s.mission.id === id && s.mission.replans > 0 &&
    s.path.length > 0 && s.trajectory.length > 0 && trajClearance(s) > 0, 5000, 'a replanned trajectory clear of the obstacle');
  const oldClear = before - radius;
  const clearTraj = trajClearance(replanned);
  await page.screenshot({ path: path.join(OUT, '3-replanned.png') });
  const from = truthLog.length;
  const end = await waitState((s) => s.mission && s.mission.id === id && s.mission.ended_t !== null, 30000, 'mission end');
  const seen = truthLog.slice(from);
  const clearTruth = Math.min(...seen.map((p) => rectDistance(p, drawn))) - radius;
  // Between two samples dt apart the vehicle is within v * dt / 2 of one of
  // them (v: the scene's speed limit, +10 % for tracking): a bound that holds
  // however sparse the samples are.
  const vmax = 1.1 * (await api('/api/scene')).limits.v;
  let bound = Infinity;
  for (let i = 1; i < seen.length; ++i) {
    const a = seen[i - 1], b = seen[i];
    bound = Math.min(bound, Math.min(rectDistance(a, drawn), rectDistance(b, drawn)) - radius - (vmax * (b.t - a.t)) / 2);
  }
  const errEnd = Math.hypot(end.truth.x - 1500, end.truth.y + 1100);
  check('obstacle across the path: replanned around it', oldClear < 0 && end.mission.status === 'reached' && clearTraj > 0,
    `old trajectory ${(-oldClear).toFixed(0)} mm into it, ${end.mission.replans} replans, new trajectory clears it by ${clearTraj.toFixed(1)} mm, ${end.mission.end_reason}, true error ${errEnd.toFixed(2)} mm`);
  check('the true vehicle never enters the obstacle', clearTruth > 0 && bound > 0,
    `least true clearance ${clearTruth.toFixed(1)} mm over ${seen.length} samples, ${bound.toFixed(1)} mm at least between them`);

  // 4b. A circle drawn across the path of a new mission: GET /api/obstacles has it, the service
  //     replans (the path in /api/state changes and keeps clear of it); then it is moved and
  //     deleted with the mouse, each reaching the service.
  await page.click('button[data-tool="goal"]');
  await clickWorld(page, -1000, -1100);
  const m2 = await waitState((s) => s.mode === 'moving' && s.path.length >= 2 && s.trajectory.length > 10, 5000, 'moving back');
  const tr2 = m2.trajectory, k2 = Math.floor(tr2.length * 0.6);
  const cc = { x: Math.round(tr2[k2][0]), y: Math.round(tr2[k2][1]) }, cr = 120;
  await page.click('button[data-tool="circle"]');
  await dragWorld(page, [cc.x, cc.y], [cc.x + cr, cc.y]);
  const withCircle = await waitState((s) => s.virtual_obstacles.length === 2, 3000, 'circle');
  const circle = (await obstacles()).find((o) => o.type === 'circle');
  check('a drawn circle reaches the service (GET /api/obstacles)',
    circle && Math.hypot(circle.x - cc.x, circle.y - cc.y) < 15 && Math.abs(circle.r - cr) < 15,
    circle ? `circle (${circle.x}, ${circle.y}) r ${circle.r}, drawn (${cc.x}, ${cc.y}) r ${cr}` : 'none');
  const oldPath = m2.path;
  const replanned2 = await waitState((s) => s.mission.id === m2.mission.id && s.mission.replans > m2.mission.replans, 5000, 'replan around the circle');
  const pathClear = polylineDistance(circle, replanned2.path) - circle.r - radius;
  const wasBlocked = polylineDistance(circle, oldPath) - circle.r - radius;
  check('the service replans around the circle (path in /api/state changes)',
    JSON.stringify(replanned2.path) !== JSON.stringify(oldPath) && wasBlocked < 0 && pathClear > 0,
    `old path ${(-wasBlocked).toFixed(0)} mm into it, new path clears it by ${pathClear.toFixed(1)} mm`);
  await page.screenshot({ path: path.join(OUT, '3a-circle.png') });
  await waitState((s) => s.mission.id === m2.mission.id && s.mission.ended_t !== null, 30000, 'mission end');
  // Move: drag the circle 300 mm along +y.
  await page.click('button[data-tool="move"]');
  await dragWorld(page, [circle.x, circle.y], [circle.x, circle.y + 300]);
  await waitState((s) => s.virtual_obstacles.some((o) => o.type === 'circle' && o.y !== circle.y), 3000, 'moved');
  const movedC = (await obstacles()).find((o) => o.type === 'circle');
  check('moving a circle reaches the service', Math.abs(movedC.y - circle.y - 300) < 15 && Math.abs(movedC.x - circle.x) < 15 && movedC.r === circle.r,
    `(${circle.x}, ${circle.y}) -> (${movedC.x}, ${movedC.y})`);
  // Move the rectangle 100 mm along +x too.
  const rect0 = (await obstacles()).find((o) => o.type === 'polygon');
  const rc = { x: (drawn.x0 + drawn.x1) / 2, y: (drawn.y0 + drawn.y1) / 2 };
  await dragWorld(page, [rc.x, rc.y], [rc.x + 100, rc.y]);
  await waitState((s) => s.virtual_obstacles.some((o) => o.type === 'polygon' && o.points[0][0] !== rect0.points[0][0]), 3000, 'rectangle moved');
  const rect1 = (await obstacles()).find((o) => o.type === 'polygon');
  check('moving a rectangle reaches the service', rect1.points.every((p, i) => Math.abs(p[0] - rect0.points[i][0] - 100) < 15 && Math.abs(p[1] - rect0.points[i][1]) < 15),
    `first corner (${rect0.points[0]}) -> (${rect1.points[0]})`);
  // Save scene (server path, --scene-out) and download: both load and contain the obstacles.
  const saidSaved = await nextMessage(page, () => page.click('#btn-save'));
  const savedPath = path.join(OUT, 'saved-scene.yaml');
  const saved = readFileSync(savedPath, 'utf8');
  const savedLoads = sceneLoads(savedPath);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#link-download')]);
  const downPath = path.join(OUT, 'downloaded-scene.yaml');
  await download.saveAs(downPath);
  const down = readFileSync(downPath, 'utf8');
  const downLoads = sceneLoads(downPath);
  const hasBoth = (t) => (t.match(/virtual \d+/g) || []).length >= 2 && t.includes(`${movedC.r}`) && t.includes(`${movedC.y}`);
  check('"save scene" writes the --scene-out file: it loads and holds the obstacles',
    /saved to/.test(saidSaved) && savedLoads.ok && hasBoth(saved), `${saidSaved}; ${savedLoads.detail}`);
  check('"download scene" gives a scene file that loads and holds the obstacles', downLoads.ok && hasBoth(down),
    `${download.suggestedFilename()}, ${down.length} bytes; ${downLoads.detail}`);
  // Delete: click one, then the other before the first answer is back (the PUTs are held
  // 300 ms on their way): the second edit must build on the first, not send it back.
  await page.click('button[data-tool="delete"]');
  const slowPut = async (route) => { await new Promise((r) => setTimeout(r, 300)); await route.continue(); };
  await page.route('**/api/obstacles', slowPut);
  await clickWorld(page, movedC.x, movedC.y);
  await clickWorld(page, rc.x + 100, rc.y);
  await waitState((s) => s.virtual_obstacles.length === 0, 5000, 'both deleted');
  await page.unroute('**/api/obstacles', slowPut);
  // The console's own list agrees once the stream has caught up.
  await page.waitForFunction(() => window.mecanum.obstacles.length === 0, null, { timeout: 3000 });
  check('deleting a circle and a rectangle in quick succession reaches the service', (await obstacles()).length === 0);
  await page.click('button[data-tool="goal"]');
  // Refusals: each shows the server's own message.
  const refusals = [];
  const inWall = await nextMessage(page, () => clickWorld(page, -100, 0));
  refusals.push(['goal in the wall', inWall, /refused \(4\d\d\): goal: not reachable/]);
  const pauseIdle = await nextMessage(page, () => page.keyboard.press(' '));
  refusals.push(['space while idle', pauseIdle, /refused \(409\): cannot pause while idle/]);
  const st2 = await api('/api/state');
  await page.click('button[data-tool="circle"]');
  const onVehicle = await nextMessage(page, () => dragWorld(page, [st2.pose.x, st2.pose.y], [st2.pose.x + 100, st2.pose.y]));
  refusals.push(['obstacle on the vehicle', onVehicle, /refused \(4\d\d\): .*vehicle/]);
  await page.click('button[data-tool="goal"]');
  for (const [what, text, re] of refusals) check(`refused (${what}) shows the server's message`, re.test(text), text);

  // 5. The E-stop button stops the vehicle and shows the alarm.
  await page.click('button[data-tool="goal"]');
  // The long way round the wall: still driving when the E-stop is pressed (the sim runs at 20x).
  await clickWorld(page, 1500, -1100);
  await waitState((s) => s.mode === 'moving' && s.speed > 100, 10000, 'moving');
  // Space pauses and resumes (along the same path).
  await page.keyboard.press(' ');
  await waitState((s) => s.mode === 'paused', 3000, 'paused by space');
  await page.waitForFunction(() => document.getElementById('btn-pause').textContent === 'Resume');
  await page.keyboard.press(' ');
  await waitState((s) => s.mode === 'moving' && s.speed > 50, 5000, 'resumed by space');
  check('space pauses and resumes', true);
  const pressSpeed = (await api('/api/state')).speed;
  await page.click('#btn-estop');
  const stopped = await waitState((s) => s.mode === 'estop' && s.firmware.state === 'Alarm', 3000, 'estop');
  await page.waitForSelector('#alarm:not([hidden])');
  const alarm = await page.textContent('#alarm');
  const badge = await page.textContent('#badge');
  // Motors off: the wheels run down within their lag (50 ms); after 0.5 s the
  // vehicle must stand still.
  const settled = await waitState((s) => s.t > stopped.t + 0.5, 3000, 'half a second later');
  const later = await waitState((s) => s.t > settled.t + 1.0, 3000, 'a second later');
  const coast = Math.hypot(settled.truth.x - stopped.truth.x, settled.truth.y - stopped.truth.y);
  const drift = Math.hypot(later.truth.x - settled.truth.x, later.truth.y - settled.truth.y);
  check('E-stop button stops the vehicle and shows the alarm',
    /E-STOP/.test(alarm) && badge === 'estop' && coast < 50 && drift < 0.5 && later.mission.end_reason === 'failed: estop',
    `badge "${badge}", banner "${alarm.slice(0, 40)}…", ${coast.toFixed(1)} mm run-down, then ${drift.toFixed(2)} mm in 1 s, mission ${later.mission.id} ${later.mission.end_reason}, speed at the press ${pressSpeed.toFixed(0)} mm/s, safety ${JSON.stringify(later.safety && later.safety.state)}`);
  await page.screenshot({ path: path.join(OUT, '4-estop.png') });
  // Rejected actions show the server's message.
  // (The banner may still show the last mission's "accepted": wait for the refusal's text.)
  await clickWorld(page, 1500, -1100);
  await page
    .waitForFunction(() => /unlock first/.test(document.querySelector('#message').textContent),
      null, { timeout: 3000 })
    .catch(() => {});
  const msg = await page.textContent('#message');
  check('a refused action shows the server\'s message', /unlock first/.test(msg), msg);
  await page.click('#btn-unlock');
  await waitState((s) => s.mode === 'idle', 3000, 'unlocked');
  // Esc is the E-stop too, from the keyboard, while driving.
  await clickWorld(page, -1600, 1100);
  await waitState((s) => s.mode === 'moving' && s.speed > 50, 5000, 'moving');
  await page.keyboard.press('Escape');
  const escStopped = await waitState((s) => s.mode === 'estop', 3000, 'estop by Esc');
  await page.waitForSelector('#alarm:not([hidden])');
  check('Esc latches the E-stop', escStopped.firmware.state === 'Alarm' || escStopped.mode === 'estop', `mode ${escStopped.mode}`);
  await page.click('#btn-unlock');
  await waitState((s) => s.mode === 'idle', 3000, 'unlocked');


  // 6. After a service restart the page reconnects by itself.
  await stopServer(server);
  await page.waitForSelector('body[data-connected="no"]');
  const offline = await page.textContent('#conn');
  await page.screenshot({ path: path.join(OUT, '5-disconnected.png') });
  // The sensor layers for every status, fields and a protective stop: the page draws what a
  // state says. Fed one state directly while the service is away (no event overwrites it; the
  // simulated bus does not produce every status).
  await page.evaluate(() => {
    const st = JSON.parse(JSON.stringify(window.mecanum.state));
    const P = st.pose;
    st.sonars = ['echo', 'clear', 'dead', 'stale'].map((status, i) => ({ address: 17 + i,
      pose: { x: P.x + 200 * Math.cos(P.phi + (i * Math.PI) / 2), y: P.y + 200 * Math.sin(P.phi + (i * Math.PI) / 2), phi: P.phi + (i * Math.PI) / 2 },
      fov: 0.5236, range_min: 40, range_max: 3000, range: status === 'echo' ? 800 : null, status, age_ms: 20 }));
    st.detected_obstacles = [[P.x + 1000, P.y], [P.x + 1000, P.y + 30]];
    st.fields = { protective: [[P.x, P.y - 300], [P.x + 500, P.y - 300], [P.x + 500, P.y + 300], [P.x, P.y + 300]],
      warning: [[P.x, P.y - 350], [P.x + 900, P.y - 350], [P.x + 900, P.y + 350], [P.x, P.y + 350]] };
    st.safety = { state: 'protective_stop', speed_limit: 0 };
    window.mecanum.state = st;
    window.mecanum.render();
  });
  const layers = await page.evaluate(() => ({
    statuses: [...document.querySelectorAll('#layer-sonars path.sonar')].map((e) => e.dataset.status).sort().join(','),
    arcs: document.querySelectorAll('#layer-sonars path.sonar-echo').length,
    detected: document.querySelectorAll('#layer-detected circle').length,
    fields: [...document.querySelectorAll('#layer-fields polygon')].map((e) => e.dataset.field).join(','),
    badge: document.getElementById('badge').textContent,
    banner: document.getElementById('safety').hidden ? '' : document.getElementById('safety').textContent,
  }));
  await page.screenshot({ path: path.join(OUT, '4a-sensor-layers.png') });
  check('sensor layers: cones by status, echo arc, detected points, fields, protective stop',
    layers.statuses === 'clear,dead,echo,stale' && layers.arcs === 1 && layers.detected === 2 &&
    layers.fields === 'warning,protective' && /protective stop/.test(layers.badge) && /PROTECTIVE STOP/.test(layers.banner),
    JSON.stringify(layers));
  server = await startServer(port, 'second');
  await page.waitForSelector('body[data-connected="yes"]', { timeout: 15000 });
  await page.waitForFunction(() => document.getElementById('badge').textContent === 'idle');
  const fresh = await api('/api/state');
  const shown = await page.evaluate(() => window.mecanum.state.t);
  check('reconnects after a service restart', /DISCONNECTED/.test(offline) && shown < 60 && fresh.virtual_obstacles.length === 0,
    `said "${offline}" while down; the new service's clock ${shown.toFixed(1)} s`);
  check('no console errors during the run', consoleErrors.filter((e) => !/ERR_CONNECTION_REFUSED|api\/events|Failed to load resource/.test(e)).length === 0,
    consoleErrors.join(' | '));
  await page.screenshot({ path: path.join(OUT, '6-reconnected.png') });
}

const guard = setTimeout(() => { console.log('FAIL the test took longer than 120 s'); process.exit(1); }, 120000);
try {
  await main();
} catch (e) {
  check('browser test ran to the end', false, e.stack || String(e));
} finally {
  if (browser) {
    try { const p = browser.pages()[0]; if (p) await p.screenshot({ path: path.join(OUT, 'last.png') }); } catch (e) { /* the page may be gone */ }
    await browser.close();
  }
  await stopServer(server);
  clearTimeout(guard);
}
const failed = results.filter((r) => !r.ok).length;
console.log(`browser test: ${((Date.now() - t0) / 1000).toFixed(1)} s wall; screenshots in ${OUT}`);
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
