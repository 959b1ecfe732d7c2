// The viewer following a live cell end to end: starts `stereocell live
// --serve 0` on a sequence of pairs, opens the page in Debian's chromium
// (headless, through playwright-core), waits until it has shown at least
// two frames (and, for a while, the end of input), then stops the live
// process with SIGTERM. Prints one JSON line: ok, errors, frames (the
// page's liveFrames), objects_listed, object_texts, solids,
// non_background_px, ended, status_text.
//
// Usage: node live.mjs <stereocell> <left glob> <right glob> <rig> <out dir> <fps>
//            [--shot screenshot.png] [more live flags, e.g. --rectified]
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { openChromium, printedAddress } from './browser.mjs';

const [cli, left, right, rig, dir, fps, ...rest] = process.argv.slice(2);
let shot = null;
const extra = [];
for (let i = 0; i < rest.length; ++i) {
  if (rest[i] === '--shot') shot = rest[++i];
  else extra.push(rest[i]);
}
const result = { ok: false };
const server = spawn(cli, ['live', '--left', left, '--right', right, '--rig', rig, '-o', dir,
  '--serve', '0', '--fps', fps, '-q', ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
let serverErr = '';
server.stderr.on('data', (d) => { serverErr += d; });
const exited = new Promise((resolve) => server.on('exit', (code, signal) => resolve({ code, signal })));
let browser;
const profile = mkdtempSync(join(tmpdir(), 'stereocell-chromium-'));
try {
  const url = await printedAddress(server, 'live', () => serverErr);
  browser = await openChromium(profile);
  const page = browser.pages()[0] || await browser.newPage();
  const consoleErrors = [];
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.viewer && (window.viewer.liveFrames.length >= 2 ||
    window.viewer.ended || window.viewer.errors.length), null, { timeout: 120000 });
  // The end of input follows the last frame; not waiting for it forever.
  await page.waitForFunction(() => window.viewer.ended || window.viewer.errors.length, null,
    { timeout: 15000 }).catch(() => {});
  result.errors = await page.evaluate(() => window.viewer.errors).then((e) => e.concat(consoleErrors));
  result.frames = await page.evaluate(() => window.viewer.liveFrames);
  result.ended = await page.evaluate(() => window.viewer.ended);
  result.solids = await page.evaluate(() => window.viewer.solids);
  result.non_background_px = await page.evaluate(() => window.viewer.countNonBackground());
  result.objects_listed = await page.locator('#objects li.object').count();
  result.object_texts = await page.locator('#objects li.object').allTextContents();
  result.status_text = await page.locator('#status').textContent();
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  result.ok = true;
} catch (e) {
  result.error = String(e);
  result.live_stderr = serverErr.slice(-4000);
} finally {
  if (browser) await browser.close();
  // live keeps serving after the end of input until SIGTERM.
  server.kill('SIGTERM');
  const killer = setTimeout(() => server.kill('SIGKILL'), 20000);
  const how = await exited;
  clearTimeout(killer);
  result.live_exit = how.signal || how.code;
  rmSync(profile, { recursive: true, force: true });
}
console.log(JSON.stringify(result));
process.exit(result.ok ? 0 : 1);
