// Benchmark of pitwall-view: a real-time race of N karts (default 16) at
// the config's 50 Hz state rate, raced without and then with a viewer whose
// page is open in headless chromium; prints the page's frame rate (measured
// in the browser with requestAnimationFrame) and the server's control
// latency p50 / p99 (Results.control_latency) of three races: without a
// viewer, with pitwall-view alone (no page open) and with the page open.
//   node view.bench.mjs --bin build/bin --out DIR --domain D --karts 16 --rounds 1
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as t from './lib.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const opt = t.args({ bin: path.join(root, 'build/bin'), out: path.join(root, 'out/bench-view'), domain: '152',
  karts: '16', rounds: '1', limit: '40' });
const N = Number(opt.karts);

function config() {
  let text = `name: "view bench ${N} karts"\ntrack: "${root}/tracks/complex.track"\nlaps: 1\n` +
    `time_limit_s: ${opt.limit}\nseed: 5\nmode: MODE_REALTIME\ntransport { domain: ${opt.domain} }\n`;
  for (let i = 0; i < N; i++)
    text += `karts { id: ${i + 1} team: ${Math.floor(i / 2) + 1} controller: "lane-follower" ` +
      `params { key: "lane" value: "${i % 4}" } }\n`;
  return t.writeConfig(path.join(opt.out, 'bench.race'), text);
}

async function race(cfg, out) {
  fs.mkdirSync(out, { recursive: true });
  const r = t.start(path.join(opt.bin, 'pitwall-race'), ['--config', cfg, '--out', out, '--bin-dir', opt.bin],
    path.join(out, 'race.log'));
  return r;
}

function latency(out) {
  const res = JSON.parse(fs.readFileSync(path.join(out, 'results.json')));
  const l = res.control_latency ?? {};
  return { p50_us: Number(l.p50_us ?? 0), p99_us: Number(l.p99_us ?? 0), samples: Number(l.samples ?? 0) };
}

async function viewerOnly(cfg, out) {
  fs.mkdirSync(out, { recursive: true });
  const { view } = await t.startView(opt.bin, ['--config', cfg], path.join(out, 'view.log'));
  const code = await (await race(cfg, out)).exited;
  if (code !== 0) throw new Error(`race with viewer failed (${code}); see ${out}`);
  view.kill('SIGTERM');
  await view.exited;
}

async function withPage(browser, cfg, out) {
  fs.mkdirSync(out, { recursive: true });
  const { view, url } = await t.startView(opt.bin, ['--config', cfg], path.join(out, 'view.log'));
  const page = await browser.newPage();
  await page.goto(url);
  await t.until('the page to load', () => page.evaluate(() => window.pitwallView.source === 'live'), 30000);
  const r = await race(cfg, out);
  await t.until('the race to run on the page', () => page.evaluate(() =>
    window.pitwallView.state?.phase === 'PHASE_RUNNING' && window.pitwallView.track !== null), 90000);
  await t.sleep(2000);  // past the start
  const sample = () => page.evaluate(() => ({ frames: window.pitwallView.frames, states: window.pitwallView.states,
    karts: window.pitwallView.state.karts.length, now: performance.now(), phase: window.pitwallView.state.phase }));
  const a = await sample();
  const windows = [];
  let prev = a, b = a;
  while (b.phase === 'PHASE_RUNNING' && b.now - a.now < 25000) {
    await t.sleep(1000);
    b = await sample();
    windows.push((1000 * (b.frames - prev.frames)) / (b.now - prev.now));
    prev = b;
  }
  const secs = (b.now - a.now) / 1000;
  const fps = { mean: (b.frames - a.frames) / secs, min_1s: Math.min(...windows), states_per_s: (b.states - a.states) / secs,
    karts: b.karts, seconds: secs };
  const code = await r.exited;
  if (code !== 0) throw new Error(`race with viewer failed (${code}); see ${out}`);
  await page.close();
  view.kill('SIGTERM');
  await view.exited;
  return fps;
}

async function main() {
  const chromium = t.findChromium();
  if (!chromium) { console.log('SKIP: chromium is not installed'); process.exit(t.SKIP); }
  fs.mkdirSync(opt.out, { recursive: true });
  const cfg = config();
  const browser = await t.launchBrowser(chromium);
  const rounds = [];
  try {
    for (let i = 0; i < Number(opt.rounds); i++) {
      const dir = (what) => path.join(opt.out, `round${i}-${what}`);
      const r = await race(cfg, dir('noview'));
      if ((await r.exited) !== 0) throw new Error(`race without viewer failed; see ${dir('noview')}`);
      await viewerOnly(cfg, dir('viewer'));
      const fps = await withPage(browser, cfg, dir('page'));
      rounds.push({ without: latency(dir('noview')), viewer: latency(dir('viewer')), page: latency(dir('page')), fps });
    }
  } finally {
    await browser.close();
  }
  const report = { karts: N, machine: `${os.cpus().length} x ${os.cpus()[0].model}, load ${os.loadavg()[0].toFixed(1)}`,
    commit: t.gitDescribe(root), rounds };
  fs.writeFileSync(path.join(opt.out, 'bench.json'), JSON.stringify(report, null, 2));
  console.log(`pitwall-view benchmark, ${N} karts, 50 Hz state; ${report.machine}; commit ${report.commit}`);
  const us = (l) => `${(l.p50_us / 1000).toFixed(2)} / ${(l.p99_us / 1000).toFixed(2)}`;
  console.log('| round | page fps mean | page fps min (1 s) | states/s on page | p50 / p99 ms, no viewer | ' +
    'viewer, no page | viewer + page |');
  console.log('|---|---|---|---|---|---|---|');
  rounds.forEach((r, i) => console.log(`| ${i + 1} | ${r.fps.mean.toFixed(1)} | ${r.fps.min_1s.toFixed(1)} | ` +
    `${r.fps.states_per_s.toFixed(1)} | ${us(r.without)} | ${us(r.viewer)} | ${us(r.page)} |`));
}

main().then(() => process.exit(0), (e) => { console.error(e.stack ?? String(e)); t.stopAll(); process.exit(1); });
