// The browser test of pitwall-view (ctest browser.view): a real real-time
// race (server + two lane followers + one human kart driven by this test's
// key presses) watched in headless chromium, then its replay.
//   node view.test.mjs --bin build/bin --out DIR --domain D [--screenshot F]
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as t from './lib.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const opt = t.args({ bin: path.join(root, 'build/bin'), out: path.join(root, 'build/test-out/browser'), domain: '151' });

const CONFIG = `name: "browser test"
track: "${root}/tracks/oval.track"
laps: 1
time_limit_s: 45
seed: 3
mode: MODE_REALTIME
transport { domain: ${opt.domain} }
karts { id: 1 team: 1 controller: "lane-follower" name: "blue-1" }
karts { id: 2 team: 2 controller: "lane-follower" name: "red-1" params { key: "lane" value: "0" } }
karts { id: 3 team: 2 controller: "human" name: "you" }
`;
const HUMAN = 3;

// The human kart in the state shown, with that state's tick.
const kartOf = (page, id) => page.evaluate((k) => {
  const state = window.pitwallView.state;
  const kart = state?.karts.find((s) => Number(s.kart) === k);
  return kart ? { ...kart, tick: state.tick } : null;
}, id);
const positions = (page) => page.evaluate(() =>
  Object.fromEntries(window.pitwallView.state.karts.map((k) => [Number(k.kart), [k.x ?? 0, k.y ?? 0]])));
const boardRows = (page) => page.$$eval('#board tbody tr', (rows) =>
  rows.map((r) => [...r.cells].map((c) => c.textContent.trim())));

// The table shown must equal results.json: order, position, name, laps, points, violations.
function checkBoard(rows, results, laps, what) {
  const want = results.karts.map((k) => [k.finished ? String(k.position) : 'DNF', k.name,
    `${Math.min(k.laps, laps)}/${laps}`, Number(k.points).toFixed(1),
    String(k.collisions_at_fault), String(k.illegal_lane_changes), String(k.track_limits)]);
  const got = rows.map((r) => [r[0], r[1], r[3], r[5], r[6], r[7], r[8]]);
  t.check(JSON.stringify(got) === JSON.stringify(want),
    `${what}: leaderboard equals results.json\n  page:    ${JSON.stringify(got)}\n  results: ${JSON.stringify(want)}`);
}

// Holds `keys` (on top of those already down) until `done(samples)` holds
// for the human kart's samples, or `timeoutMs` (a loaded machine may stall
// the race for a while: nothing here is timed); returns the samples.
async function hold(page, keys, done, timeoutMs = 30000) {
  for (const k of keys) await page.keyboard.down(k);
  const samples = [];
  const end = Date.now() + timeoutMs;
  while (Date.now() < end) {
    const k = await kartOf(page, HUMAN);
    if (!samples.length || k.tick !== samples.at(-1).tick) samples.push(k);  // each state once
    if (done(samples)) break;
    await t.sleep(50);
  }
  return samples;
}
async function release(page, keys) { for (const k of keys) await page.keyboard.up(k); }

// Heading change along the samples, unwrapped (radians, positive = left).
function turned(samples) {
  let sum = 0;
  for (let i = 1; i < samples.length; i++) {
    let d = (samples[i].heading ?? 0) - (samples[i - 1].heading ?? 0);
    while (d > Math.PI) d -= 2 * Math.PI;
    while (d < -Math.PI) d += 2 * Math.PI;
    sum += d;
  }
  return sum;
}

async function live(browser, out) {
  const config = t.writeConfig(path.join(out, 'race.race'), CONFIG);
  const server = t.start(path.join(opt.bin, 'pitwall-server'), ['--config', config, '--out', out],
    path.join(out, 'server.log'));
  const { view, url } = await t.startView(opt.bin, ['--config', config, '--drive', String(HUMAN)],
    path.join(out, 'view.log'));
  for (const k of [1, 2]) t.start(path.join(opt.bin, 'pitwall-agent'), ['--config', config, '--kart', String(k)],
    path.join(out, `agent${k}.log`));
  const page = await browser.newPage();
  page.on('pageerror', (e) => { throw new Error(`page error: ${e.message}`); });
  await page.goto(url);
  await t.until('the race to start on the page', () => page.evaluate(() =>
    window.pitwallView.track && window.pitwallView.state?.phase === 'PHASE_RUNNING'), 90000);
  t.check(await page.$eval('#drive', (e) => !e.hidden), 'the page offers to drive the human kart');
  const before = await positions(page);

  const still = await kartOf(page, HUMAN);
  const speed = (k) => k.speed ?? 0;
  const accel = await hold(page, ['ArrowUp'], (ss) => speed(ss.at(-1)) > 3);
  const fast = accel.at(-1);
  t.check(speed(fast) > 3 && (fast.throttle ?? 0) > 0.5,
    `ArrowUp accelerates the human kart (speed ${speed(still).toFixed(2)} -> ${speed(fast).toFixed(2)} m/s, throttle ${fast.throttle})`);
  // Turning: once the steer in force follows the key (it ramps from where
  // it was), the heading must turn that way.
  const answering = (ss, sign) => {
    const i = ss.findIndex((k) => sign * (k.steer ?? 0) > 0.5);
    return i < 0 ? [] : ss.slice(i);
  };
  const steered = (ss, sign) => sign * turned(answering(ss, sign)) > 0.1;
  const left = answering(await hold(page, ['ArrowLeft'], (ss) => steered(ss, 1)), 1);
  await release(page, ['ArrowLeft']);
  t.check(left.length > 1 && turned(left) > 0.1,
    `ArrowLeft turns it left (steer ${left[0]?.steer ?? 'never > 0.5'}, heading ${turned(left).toFixed(3)} rad)`);
  const right = answering(await hold(page, ['ArrowRight'], (ss) => steered(ss, -1)), -1);
  await release(page, ['ArrowRight', 'ArrowUp']);
  t.check(right.length > 1 && turned(right) < -0.1,
    `ArrowRight turns it right (steer ${right[0]?.steer ?? 'never < -0.5'}, heading ${turned(right).toFixed(3)} rad)`);
  const top = await kartOf(page, HUMAN);
  // Until the brake is in force (the pedal ramps down from throttle) and has
  // taken speed off: a slowdown with the throttle still on (a wall) is not it.
  const braking = await hold(page, ['ArrowDown'], (ss) => (ss.at(-1).throttle ?? 0) < 0 &&
    (speed(ss.at(-1)) < speed(top) - 1 || speed(ss.at(-1)) < 0));
  await release(page, ['ArrowDown']);
  t.check(speed(braking.at(-1)) < speed(top) && (braking.at(-1).throttle ?? 0) < 0,
    `ArrowDown brakes it (speed ${speed(top).toFixed(2)} -> ${speed(braking.at(-1)).toFixed(2)} m/s)`);

  await t.sleep(1500);
  const after = await positions(page);
  for (const id of Object.keys(before)) {
    const d = Math.hypot(after[id][0] - before[id][0], after[id][1] - before[id][1]);
    t.check(d > 1, `kart ${id} moves on the page (${d.toFixed(1)} m)`);
  }
  await page.screenshot({ path: path.join(out, 'live.png') });
  if (opt.screenshot) fs.copyFileSync(path.join(out, 'live.png'), opt.screenshot);

  await t.until('the results on the page', () => page.evaluate(() => window.pitwallView.results !== null), 120000, 250);
  await t.until('the server to exit', () => server.exitCode !== null, 30000);
  t.check(server.exitCode === 0, 'the server finished the race');
  const results = JSON.parse(fs.readFileSync(path.join(out, 'results.json')));
  await t.until('the final leaderboard', () => page.$eval('#board-note', (e) => e.textContent.includes('final')), 10000);
  checkBoard(await boardRows(page), results, 1, 'live');
  t.check(results.karts.find((k) => k.kart === HUMAN).controller === 'human', 'the human kart raced');
  await page.close();
  view.kill('SIGTERM');
  await view.exited;
  return results;
}

async function replay(browser, out, results) {
  const { view, url } = await t.startView(opt.bin, ['--replay', path.join(out, 'race.replay')],
    path.join(out, 'view-replay.log'));
  const page = await browser.newPage();
  page.on('pageerror', (e) => { throw new Error(`page error: ${e.message}`); });
  await page.goto(url);
  await t.until('the replay on the page', () => page.evaluate(() => window.pitwallView.state !== null), 60000);
  const end = Number(await page.$eval('#seek', (e) => e.max));
  t.check(end > 20, `the replay lasts ${end.toFixed(1)} s`);
  const seekTo = (v) => page.$eval('#seek', (e, x) => { e.value = String(x); e.dispatchEvent(new Event('input')); }, v);
  const shown = () => page.evaluate(() => ({ time: window.pitwallView.state.time ?? 0,
    karts: window.pitwallView.state.karts.map((k) => [k.x ?? 0, k.y ?? 0]),
    events: window.pitwallView.eventRows.length }));
  await seekTo(end / 2);
  const mid = await shown();
  t.check(Math.abs(mid.time - end / 2) < 0.05, `seek to ${(end / 2).toFixed(2)} s shows ${mid.time.toFixed(2)} s`);
  await seekTo(end / 4);
  const quarter = await shown();
  t.check(Math.abs(quarter.time - end / 4) < 0.05 && JSON.stringify(quarter.karts) !== JSON.stringify(mid.karts),
    `seeking back to ${(end / 4).toFixed(2)} s moves the karts back (${quarter.time.toFixed(2)} s)`);
  t.check(quarter.events <= mid.events, `the event log is rebuilt on seek (${quarter.events} <= ${mid.events})`);
  await page.select('#speed', '4');
  await page.click('#play');
  await t.sleep(1500);
  await page.click('#play');
  const paused = await shown();
  t.check(paused.time > quarter.time + 1, `play at 4x advances (${quarter.time.toFixed(2)} -> ${paused.time.toFixed(2)} s)`);
  await t.sleep(700);
  t.check((await shown()).time === paused.time, 'pause stops the replay');
  await seekTo(end);
  await t.until('the final leaderboard of the replay', () => page.$eval('#board-note', (e) => e.textContent.includes('final')), 10000);
  checkBoard(await boardRows(page), results, 1, 'replay end');
  await page.close();
  view.kill('SIGTERM');
  await view.exited;
}

async function main() {
  const chromium = t.findChromium();
  if (!chromium) {
    console.log('SKIP: chromium is not installed (tools/setup.sh installs it: apt-get install chromium)');
    process.exit(t.SKIP);
  }
  fs.rmSync(opt.out, { recursive: true, force: true });
  fs.mkdirSync(opt.out, { recursive: true });
  const browser = await t.launchBrowser(chromium);
  try {
    const results = await live(browser, opt.out);
    await replay(browser, opt.out, results);
  } finally {
    await browser.close();
  }
  console.log('browser test passed');
}

main().then(() => process.exit(0), (e) => {
  console.error(e.stack ?? String(e));
  t.stopAll();
  process.exit(1);
});
