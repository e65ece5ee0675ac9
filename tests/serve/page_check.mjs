// Loads the page of a running `endo serve` in headless Chromium over the DevTools protocol and
// reports what a person would see: script errors, the page ready, the 3D view's frame rate,
// a slider move reaching the robot, and a screenshot whose 3D canvas is checked as not blank.
// Usage: node --experimental-websocket page_check.mjs URL SCREENSHOT.png   (exit 0: all good)
import { spawn } from 'node:child_process';
import { writeFileSync } from 'node:fs';

const [url, shot] = process.argv.slice(2);
const port = 9300 + Math.floor(Math.random() * 500);
const browser = spawn('chromium', ['--headless=new', '--no-sandbox', '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader', `--remote-debugging-port=${port}`, '--window-size=1400,900',
  'about:blank'], { stdio: 'ignore' });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const fail = (why) => { console.log(`page: FAIL ${why}`); browser.kill(); process.exit(1); };
setTimeout(() => fail('timed out'), 60000).unref();

let targets = null;
for (let i = 0; i < 100 && !targets; i++) {
  try { targets = await (await fetch(`http://127.0.0.1:${port}/json/list`)).json(); } catch { await sleep(100); }
}
if (!targets) fail('chromium did not start');
const page = targets.find((t) => t.type === 'page');
const ws = new WebSocket(page.webSocketDebuggerUrl);
await new Promise((r) => ws.addEventListener('open', r));
let id = 0;
const pending = new Map();
const errors = [];
ws.addEventListener('message', (m) => {
  const msg = JSON.parse(m.data);
  if (msg.id && pending.has(msg.id)) { pending.get(msg.id)(msg); pending.delete(msg.id); }
  if (msg.method === 'Runtime.exceptionThrown') errors.push(msg.params.exceptionDetails.exception?.description || msg.params.exceptionDetails.text);
  if (msg.method === 'Runtime.consoleAPICalled' && msg.params.type === 'error') errors.push(msg.params.args.map((a) => a.value).join(' '));
});
const send = (method, params = {}) => new Promise((r) => { pending.set(++id, r); ws.send(JSON.stringify({ id, method, params })); });
const evaluate = async (expr) => (await send('Runtime.evaluate', { expression: expr, awaitPromise: true, returnByValue: true })).result?.result?.value;

await send('Runtime.enable');
await send('Page.enable');
const t0 = Date.now();
await send('Page.navigate', { url });
let ready = false;
for (let i = 0; i < 200 && !ready; i++) { ready = await evaluate('window.endoReady === true'); if (!ready) await sleep(50); }
const loadMs = Date.now() - t0;
if (!ready) fail(`page not ready: ${errors.join('; ') || 'no error reported'}`);
const f0 = await evaluate('window.endoFrames');
await sleep(1000);
const fps = (await evaluate('window.endoFrames')) - f0;
// A slider move: theta2 of segment 0 to 40 deg, as a user drags it.
await evaluate(`(() => { const s = document.getElementById('t2-0'); s.value = 40; s.dispatchEvent(new Event('input')); })()`);
let theta2 = null;
for (let i = 0; i < 40 && theta2 === null; i++) {
  await sleep(100);
  theta2 = await evaluate(`fetch('/api/state').then(r => r.json()).then(s => s.pose ? s.pose.theta2_deg[0] : null)`);
}
// The 3D canvas is not blank: pixels of more than a few colours.
const colours = await evaluate(`(() => {
  const c = document.getElementById('canvas'); const g = document.createElement('canvas');
  g.width = 200; g.height = 150; const ctx = g.getContext('2d'); ctx.drawImage(c, 0, 0, 200, 150);
  const d = ctx.getImageData(0, 0, 200, 150).data; const seen = new Set();
  for (let i = 0; i < d.length; i += 4) seen.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
  return seen.size; })()`);
await evaluate(`document.getElementById('stop').click()`);
await sleep(300);
const state = await evaluate(`fetch('/api/state').then(r => r.json()).then(s => s.state)`);
const png = await send('Page.captureScreenshot', { format: 'png' });
if (shot) writeFileSync(shot, Buffer.from(png.result.data, 'base64'));
console.log(`page: load ${loadMs} ms, ${fps.toFixed(1)} frames/s, slider -> theta2 ${theta2}, canvas colours ${colours}, after stop ${state}`);
browser.kill();
if (errors.length) fail(`script errors: ${errors.join('; ')}`);
if (theta2 === null || Math.abs(theta2 - 40) > 0.01) fail('the slider move did not reach the robot');
if (colours < 8) fail('the 3D view is blank');
if (state !== 'holding' && state !== 'relaxed') fail(`stop left the robot ${state}`);
console.log('page: ok');
process.exit(0);
