import puppeteer from 'puppeteer-core';
const browser = await puppeteer.launch({ executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--window-size=1400,1000'] });
const page = await browser.newPage();
await page.setViewport({ width: 1400, height: 1000 });
page.on('console', (m) => console.log('console:', m.text()));
page.on('pageerror', (e) => console.log('pageerror:', e.message));
await page.goto('file://' + process.argv[2] + '/index.html');
await page.waitForFunction(() => window.mcpcViewer !== undefined, { timeout: 20000 });
console.log(await page.evaluate(() => JSON.stringify({ ready: mcpcViewer.ready, err: mcpcViewer.error, r: mcpcViewer.ready && mcpcViewer.renderer() })));
await page.evaluate((t) => mcpcViewer.seek(t), Number(process.argv[3] || 3));
await page.screenshot({ path: process.argv[4] || '/tmp/shot.png' });
await browser.close();
