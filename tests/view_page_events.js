// view_page_events.js: appended by tests/check_view_page.cmake to a copy of a `reliefdf view` page (the
// page itself has no test hooks). Once the page reads "ready", it works every control as a user
// would, by keyboard, pointer, wheel and the panel's inputs, waits for the frame each time, and
// checks that #status still reads "ready" and that the view changed as asked. The verdict goes to
// #test-result: "pass", or "fail: WHAT".
'use strict';
(() => {
  const status = document.getElementById('status');
  const canvas = document.getElementById('view');
  const result = document.createElement('div');
  result.id = 'test-result';
  result.textContent = 'running';
  document.body.appendChild(result);
  const frame = () => new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve)));
  const until = async (test, what) => {
    for (let i = 0; i < 400; ++i) {
      if (test()) return;
      await new Promise((resolve) => setTimeout(resolve, 50));
    }
    throw new Error(`timed out waiting for ${what} (status '${status.textContent}')`);
  };
  const ready = (what) => {
    if (!status.textContent.startsWith('ready')) throw new Error(`after ${what}: status '${status.textContent}'`);
  };
  const key = async (k, options = {}) => {
    window.dispatchEvent(new KeyboardEvent('keydown', { key: k, bubbles: true, ...options }));
    await frame();
    ready(`key ${k}`);
  };
  const field = (id) => document.getElementById(id);
  const pointer = (type, x, y, options = {}) =>
    canvas.dispatchEvent(new PointerEvent(type, { pointerId: 7, clientX: x, clientY: y, bubbles: true, isPrimary: true, ...options }));

  async function run() {
    await until(() => status.textContent.startsWith('ready'), 'the first frame');
    const elevation = () => Number(field('elevation').value), azimuth = () => Number(field('azimuth').value);
    for (const k of ['1', '2', '3', 'f', 'f', 'f', 'l', 'l', 'm', '+', '+', '-', 'm', 'h', 'h', 'h', 's', 's', '[', ']', 'ArrowLeft', 'ArrowUp'])
      await key(k);
    if (field('light_azimuth').value !== '115' || field('light_elevation').value !== '55')
      throw new Error(`the arrow keys: light ${field('light_elevation').value},${field('light_azimuth').value}`);
    // Orbit: drag right and down.
    const e0 = elevation(), a0 = azimuth();
    pointer('pointerdown', 40, 40, { button: 0, buttons: 1 });
    pointer('pointermove', 60, 50, { buttons: 1 });
    pointer('pointerup', 60, 50);
    await frame();
    ready('the orbit drag');
    if (!(elevation() > e0 && azimuth() < a0)) throw new Error(`the orbit drag: camera ${elevation()},${azimuth()} from ${e0},${a0}`);
    // Pan: shift-drag; zoom: the wheel.
    pointer('pointerdown', 40, 40, { button: 0, buttons: 1, shiftKey: true });
    pointer('pointermove', 50, 45, { buttons: 1, shiftKey: true });
    pointer('pointerup', 50, 45);
    await frame();
    ready('the pan drag');
    const d0 = Number(field('distance').value);
    canvas.dispatchEvent(new WheelEvent('wheel', { deltaY: 100, bubbles: true, cancelable: true }));
    await frame();
    ready('the wheel');
    if (!(Number(field('distance').value) > d0)) throw new Error(`the wheel: distance ${field('distance').value} from ${d0}`);
    // The panel's inputs.
    const set = async (id, value) => {
      const input = field(id);
      if (input.type === 'checkbox') input.checked = value;
      else input.value = value;
      input.dispatchEvent(new Event(input.type === 'range' ? 'input' : 'change', { bubbles: true }));
      await frame();
      ready(`${id} = ${value}`);
    };
    await set('variant', 'donnelly');
    await set('lookup', 'hardware');
    await set('filter', 'nearest');
    await set('mode', 'fixed');
    await set('steps', '8');
    await set('heat', 'steps');
    await set('shadows', true);
    await set('depth', '2');
    await set('size', '96x64');
    if (canvas.width !== 96 || canvas.height !== 64) throw new Error(`size: the canvas is ${canvas.width}x${canvas.height}`);
    // Copy view: the camera into the URL, in render's terms.
    await key('c');
    for (const part of ['camera=', 'distance=', 'size=96x64', 'filter=nearest', 'variant=donnelly', 'lookup=hardware', 'shadows=1', 'mode=fixed&steps=8', 'heat=steps', 'depth=2'])
      if (!location.hash.includes(part)) throw new Error(`copy view: '${location.hash}' has no ${part}`);
    if (!field('command').value.startsWith('reliefdf render ')) throw new Error(`the render command: '${field('command').value}'`);
    await key('r');
    if (field('variant').value !== 'refined' || field('filter').value !== 'trilinear') throw new Error('reset: not the defaults');
  }
  run().then(() => { result.textContent = 'pass'; }, (e) => { result.textContent = `fail: ${e.message}`; });
})();
