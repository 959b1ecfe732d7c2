// The viewer end to end: starts `stereocell serve` on a run folder, opens
// the page in Debian's chromium (headless, through playwright-core) and
// checks that the 3D view draws, that the objects are listed, and that a
// matcher slider changes the disparity picture. Prints one JSON line.
//
// Usage: node viewer.mjs <stereocell> <run dir> <screenshot.png>
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { openChromium, printedAddress } from './browser.mjs';

const [cli, dir, shot] = process.argv.slice(2);
const result = { ok: false };
const server = spawn(cli, ['serve', dir, '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
let serverErr = '';
server.stderr.on('data', (d) => { serverErr += d; });
const url = await printedAddress(server, 'serve', () => serverErr);
const profile = mkdtempSync(join(tmpdir(), 'stereocell-chromium-'));
let browser;
try {
  browser = await openChromium(profile);
  const page = browser.pages()[0] || await browser.newPage();
  const consoleErrors = [];
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.viewer && (window.viewer.ready || window.viewer.errors.length),
    null, { timeout: 120000 });
  result.errors = await page.evaluate(() => window.viewer.errors).then((e) => e.concat(consoleErrors));
  result.non_background_px = await page.evaluate(() => window.viewer.countNonBackground());
  result.objects_listed = await page.locator('#objects li.object').count();
  result.object_texts = await page.locator('#objects li.object').allTextContents();
  const before = await page.evaluate(() => window.viewer.disparityChecksum());
  // Move a slider: the number of disparities, to half of what it is.
  const slider = page.locator('#slider-num_disparities');
  const was = Number(await slider.inputValue());
  const now = Math.max(16, Math.round(was / 2 / 16) * 16);
  await slider.evaluate((el, v) => {
    el.value = String(v);
    el.dispatchEvent(new Event('input'));
    el.dispatchEvent(new Event('change'));
  }, now === was ? was + 16 : now);
  await page.waitForFunction(() => window.viewer.disparityUpdates >= 1, null, { timeout: 120000 });
  result.disparity_changed = before !== await page.evaluate(() => window.viewer.disparityChecksum());
  result.matcher_text = await page.locator('#matcher-text').textContent();
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  result.ok = true;
} catch (e) {
  result.error = String(e);
} finally {
  if (browser) await browser.close();
  server.kill('SIGTERM');
  rmSync(profile, { recursive: true, force: true });
}
console.log(JSON.stringify(result));
process.exit(result.ok ? 0 : 1);
