// Benchmark of pitwall-view: real-time races of N karts (default 16) at the
// config's 50 Hz state rate, raced without and then with a viewer; prints the
// page's frame rate (measured in the browser with requestAnimationFrame) and
// the server's control latency p50 / p99 (Results.control_latency). The race
// runs at timing.realtime_priority (--realtime-priority, default 20; 0: normal
// scheduling), as a live race with spectators on its machine should
// (common/scheduling.h). Each round races these conditions one after the
// other on the same machine:
//   noview         no viewer
//   viewer         pitwall-view alone, at its default priority (nice 19)
//   viewer-normal  pitwall-view alone, --priority normal
//   page           the viewer and its page open in headless chromium
//   page-low       the same, chromium at nice 19: a stand-in for the usual
//                  case of a browser on the spectator's own machine
//   node view.bench.mjs --bin build/bin --out DIR --domain D --karts 16 --rounds 1
//        [--conditions a,b] [--realtime-priority P]
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import * as t from './lib.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const opt = t.args({ bin: path.join(root, 'build/bin'), out: path.join(root, 'out/bench-view'), domain: '152',
  karts: '16', rounds: '1', limit: '40', 'realtime-priority': '20',
  conditions: 'noview,viewer,viewer-normal,page,page-low' });
const N = Number(opt.karts);

function config() {
  let text = `name: "view bench ${N} karts"\ntrack: "${root}/tracks/complex.track"\nlaps: 1\n` +
    `time_limit_s: ${opt.limit}\nseed: 5\nmode: MODE_REALTIME\ntransport { domain: ${opt.domain} }\n` +
    `timing { realtime_priority: ${opt['realtime-priority']} }\n`;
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

async function viewerOnly(cfg, out, viewArgs) {
  fs.mkdirSync(out, { recursive: true });
  const { view } = await t.startView(opt.bin, ['--config', cfg, ...viewArgs], path.join(out, 'view.log'));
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

// chromium started through nice: its processes and threads inherit nice 19.
function niceChromium(chromium) {
  const wrapper = path.join(opt.out, 'chromium-nice19.sh');
  fs.writeFileSync(wrapper, `#!/bin/sh\nexec nice -n 19 '${chromium}' "$@"\n`, { mode: 0o755 });
  return wrapper;
}

async function runCondition(what, cfg, out, browsers) {
  if (what === 'noview') {
    const r = await race(cfg, out);
    if ((await r.exited) !== 0) throw new Error(`race without viewer failed; see ${out}`);
  } else if (what === 'viewer' || what === 'viewer-normal') {
    await viewerOnly(cfg, out, what === 'viewer' ? [] : ['--priority', 'normal']);
  } else if (what === 'page' || what === 'page-low') {
    return withPage(await browsers[what](), cfg, out);
  } else {
    throw new Error(`unknown condition ${what}`);
  }
  return null;
}

async function main() {
  const chromium = t.findChromium();
  if (!chromium) { console.log('SKIP: chromium is not installed'); process.exit(t.SKIP); }
  fs.mkdirSync(opt.out, { recursive: true });
  const cfg = config();
  const conditions = opt.conditions.split(',');
  const open = {};
  const browsers = {
    page: async () => (open.page ??= await t.launchBrowser(chromium)),
    'page-low': async () => (open.low ??= await t.launchBrowser(niceChromium(chromium))),
  };
  const rounds = [];
  try {
    for (let i = 0; i < Number(opt.rounds); i++) {
      const round = { latency: {}, fps: {} };
      for (const what of conditions) {
        const out = path.join(opt.out, `round${i}-${what}`);
        const fps = await runCondition(what, cfg, out, browsers);
        round.latency[what] = latency(out);
        if (fps) round.fps[what] = fps;
        console.log(`round ${i + 1} ${what}: p50 ${round.latency[what].p50_us.toFixed(0)} us, p99 ${round.latency[what].p99_us.toFixed(0)} us` +
          (fps ? `, page ${fps.mean.toFixed(1)} fps (slowest 1 s ${fps.min_1s.toFixed(1)})` : ''));
      }
      rounds.push(round);
    }
  } finally {
    for (const b of Object.values(open)) await b.close();
  }
  const report = { karts: N, realtime_priority: Number(opt['realtime-priority']), machine: `${os.cpus().length} x ${os.cpus()[0].model}, load ${os.loadavg()[0].toFixed(1)}`,
    commit: t.gitDescribe(root), rounds };
  fs.writeFileSync(path.join(opt.out, 'bench.json'), JSON.stringify(report, null, 2));
  console.log(`pitwall-view benchmark, ${N} karts, 50 Hz state, realtime_priority ${report.realtime_priority}; ` +
    `${report.machine}; commit ${report.commit}`);
  const base = (r) => r.latency.noview;
  const cell = (r, what) => {
    const l = r.latency[what], b = base(r);
    const rel = (v, w) => (b && what !== 'noview' ? ` (${v >= w ? '+' : ''}${(100 * (v / w - 1)).toFixed(0)} %)` : '');
    return `${(l.p50_us / 1000).toFixed(2)}${rel(l.p50_us, b?.p50_us)} / ${(l.p99_us / 1000).toFixed(2)}` +
      `${rel(l.p99_us, b?.p99_us)}`;
  };
  console.log('control latency p50 / p99 (ms), change against noview in the same round:');
  console.log(`| round | ${conditions.join(' | ')} |`);
  console.log(`|---|${conditions.map(() => '---').join('|')}|`);
  rounds.forEach((r, i) => console.log(`| ${i + 1} | ${conditions.map((c) => cell(r, c)).join(' | ')} |`));
  // One race's tail on shared cores varies between races, so the verdict is
  // the median over rounds of each condition's change against the unwatched
  // race of its own round.
  const median = (xs) => { const v = [...xs].sort((a, b) => a - b); const m = v.length >> 1;
    return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2; };
  const change = (what, key) => median(rounds.map((r) => r.latency[what][key] / r.latency.noview[key] - 1));
  console.log(`median change against noview over ${rounds.length} round(s):`);
  for (const what of conditions.filter((c) => c !== 'noview')) {
    const p50 = change(what, 'p50_us'), p99 = change(what, 'p99_us');
    const within = Math.abs(p50) <= 0.1 && Math.abs(p99) <= 0.1 ? 'within 10 %' : 'NOT within 10 %';
    console.log(`  ${what}: p50 ${(100 * p50).toFixed(1)} %, p99 ${(100 * p99).toFixed(1)} % (${within})`);
  }
  console.log('page frame rate: mean, slowest 1 s, states/s received:');
  rounds.forEach((r, i) => Object.entries(r.fps).forEach(([c, f]) => console.log(
    `round ${i + 1} ${c}: ${f.mean.toFixed(1)} fps, ${f.min_1s.toFixed(1)}, ${f.states_per_s.toFixed(1)} states/s`)));
}

main().then(() => process.exit(0), (e) => { console.error(e.stack ?? String(e)); t.stopAll(); process.exit(1); });
