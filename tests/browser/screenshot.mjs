// Screenshot of a live view (docs/live-view.png): waits until the race on
// the page has run for --after seconds, then saves the page.
//   node screenshot.mjs --url http://127.0.0.1:8080/ --after 25 --out docs/live-view.png
import * as t from './lib.mjs';

const opt = t.args({ url: 'http://127.0.0.1:8080/', after: '25', out: 'live-view.png' });
const chromium = t.findChromium();
if (!chromium) { console.log('SKIP: chromium is not installed'); process.exit(t.SKIP); }
const browser = await t.launchBrowser(chromium);
try {
  const page = await browser.newPage();
  await page.goto(opt.url);
  await t.until(`${opt.after} s of race on the page`, () => page.evaluate((s) =>
    window.pitwallView.state?.phase === 'PHASE_RUNNING' && (window.pitwallView.state.time ?? 0) >= s, Number(opt.after)),
  300000, 200);
  await t.sleep(300);
  await page.screenshot({ path: opt.out });
  console.log(`wrote ${opt.out}`);
} finally {
  await browser.close();
}
