// Shared by the browser test and the benchmark: processes of a race, the
// viewer's address, headless Debian chromium through puppeteer-core.
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';

export const SKIP = 77;  // ctest SKIP_RETURN_CODE

export function args(defaults) {
  const out = { ...defaults };
  const argv = process.argv.slice(2);
  for (let i = 0; i < argv.length; i += 2) out[argv[i].replace(/^--/, '')] = argv[i + 1];
  return out;
}

export function findChromium() {
  for (const c of [process.env.CHROMIUM, '/usr/bin/chromium', '/usr/bin/chromium-browser']) {
    if (c && fs.existsSync(c)) return c;
  }
  return null;
}

export async function launchBrowser(executablePath, width = 1400, height = 820) {
  let puppeteer;
  try {
    ({ default: puppeteer } = await import('puppeteer-core'));
  } catch (e) {
    throw new Error(`puppeteer-core is not installed (${e.message}): run tools/setup.sh, ` +
      'or npm ci in tests/browser');
  }
  return puppeteer.launch({
    executablePath,
    headless: true,
    protocolTimeout: 240000,
    args: ['--no-sandbox', '--disable-dev-shm-usage', '--disable-background-timer-throttling',
      '--disable-renderer-backgrounding', `--window-size=${width},${height}`],
    defaultViewport: { width, height },
  });
}

const children = [];
export function start(bin, argv, logPath) {
  const log = fs.openSync(logPath, 'w');
  const child = spawn(bin, argv, { stdio: ['ignore', 'pipe', log] });
  child.stdoutText = '';
  child.stdout.on('data', (d) => { child.stdoutText += d; fs.appendFileSync(logPath, d); });
  child.exited = new Promise((resolve) => child.on('exit', (code, signal) => resolve(code ?? signal)));
  children.push(child);
  return child;
}

export function stopAll() {
  for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGTERM');
}
process.on('exit', stopAll);

export async function until(what, fn, timeoutMs = 60000, everyMs = 100) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
    await sleep(everyMs);
  }
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Starts pitwall-view and returns its child process and page address.
export async function startView(bin, argv, logPath) {
  const view = start(path.join(bin, 'pitwall-view'), [...argv, '--port', '0'], logPath);
  const url = await until('the viewer\'s address', () => {
    if (view.exitCode !== null) throw new Error(`pitwall-view exited (${view.exitCode}); see ${logPath}`);
    return /(http:\/\/\S+)/.exec(view.stdoutText)?.[1];
  }, 60000);
  return { view, url };
}

export function writeConfig(file, text) {
  fs.mkdirSync(path.dirname(file), { recursive: true });
  fs.writeFileSync(file, text);
  return file;
}

export function check(cond, message) {
  if (!cond) throw new Error(`FAILED: ${message}`);
  console.log(`ok: ${message}`);
}

export function gitDescribe(root) {
  try { return execFileSync('git', ['-C', root, 'rev-parse', '--short', 'HEAD']).toString().trim(); } catch { return '?'; }
}
