// fspa job sheet: the inflated shape on a 2D canvas, drawn back to front (painter's
// algorithm) with two-sided Lambert shading; drag rotates, the wheel zooms. No libraries.
(function () {
  "use strict";
  var block = document.getElementById("fspa-mesh");
  var canvas = document.getElementById("fspa-view");
  if (!block || !canvas || !canvas.getContext) { return; }
  var data = JSON.parse(block.textContent);
  var ctx = canvas.getContext("2d");
  var tris = data.tris, face = data.face, frames = data.frames, unit = data.unit;
  var nt = face.length;
  var views = { oblique: [-0.6, 1.0], plan: [0, 0], side: [0, Math.PI / 2], end: [Math.PI / 2, Math.PI / 2] };
  var state = { frame: frames.length - 1, yaw: views.oblique[0], tilt: views.oblique[1], zoom: 1 };
  var order = new Uint32Array(nt), depth = new Float64Array(nt);
  for (var t = 0; t < nt; t++) { order[t] = t; }
  var colours = [[70, 130, 200], [230, 140, 60]];
  // the fit: centre and size of the highest pressure's shape
  var last = frames[frames.length - 1].x, lo = [1e300, 1e300, 1e300], hi = [-1e300, -1e300, -1e300];
  for (var i = 0; i < last.length; i++) {
    var k = i % 3, v = last[i] * unit;
    if (v < lo[k]) { lo[k] = v; }
    if (v > hi[k]) { hi[k] = v; }
  }
  var centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
  var size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-6);
  var pending = false;

  function draw() {
    pending = false;
    var x = frames[state.frame].x, n = x.length / 3;
    var W = canvas.width, H = canvas.height;
    var cy = Math.cos(state.yaw), sy = Math.sin(state.yaw), ct = Math.cos(state.tilt), st = Math.sin(state.tilt);
    var sx = new Float64Array(n), sv = new Float64Array(n), sz = new Float64Array(n);
    for (var i = 0; i < n; i++) {
      var X = x[3 * i] * unit - centre[0], Y = x[3 * i + 1] * unit - centre[1], Z = x[3 * i + 2] * unit - centre[2];
      var x1 = cy * X - sy * Y, y1 = sy * X + cy * Y;
      // tilt about the screen's horizontal axis: 0 looks straight down, pi/2 from the side
      sx[i] = x1;
      sv[i] = ct * y1 + st * Z;
      sz[i] = -st * y1 + ct * Z;
    }
    var s = state.zoom * 0.92 * Math.min(W, H * 2.2) / size;
    for (var t = 0; t < nt; t++) {
      depth[t] = sz[tris[3 * t]] + sz[tris[3 * t + 1]] + sz[tris[3 * t + 2]];
    }
    order.sort(function (a, b) { return depth[a] - depth[b]; });
    ctx.fillStyle = "#fafafa";
    ctx.fillRect(0, 0, W, H);
    for (var q = 0; q < nt; q++) {
      var tt = order[q], a = tris[3 * tt], b = tris[3 * tt + 1], c = tris[3 * tt + 2];
      var ux = sx[b] - sx[a], uy = sv[b] - sv[a], uz = sz[b] - sz[a];
      var vx = sx[c] - sx[a], vy = sv[c] - sv[a], vz = sz[c] - sz[a];
      var nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      var len = Math.sqrt(nx * nx + ny * ny + nz * nz) || 1;
      var shade = 0.35 + 0.65 * Math.abs((0.3 * nx - 0.4 * ny + 0.866 * nz) / len);
      var col = colours[face[tt]];
      ctx.fillStyle = "rgb(" + Math.round(col[0] * shade) + "," + Math.round(col[1] * shade) + "," + Math.round(col[2] * shade) + ")";
      ctx.strokeStyle = ctx.fillStyle;
      ctx.beginPath();
      ctx.moveTo(W / 2 + s * sx[a], H / 2 - s * sv[a]);
      ctx.lineTo(W / 2 + s * sx[b], H / 2 - s * sv[b]);
      ctx.lineTo(W / 2 + s * sx[c], H / 2 - s * sv[c]);
      ctx.closePath();
      ctx.fill();
      ctx.stroke();
    }
    ctx.fillStyle = "#1b1f24";
    ctx.font = "28px sans-serif";
    ctx.fillText(frames[state.frame].p + " kPa", 20, 40);
  }

  function redraw() {
    if (!pending) {
      pending = true;
      window.requestAnimationFrame(draw);
    }
  }

  var buttons = document.getElementById("fspa-frames");
  frames.forEach(function (f, k) {
    var b = document.createElement("button");
    b.type = "button";
    b.textContent = f.p + " kPa";
    b.addEventListener("click", function () {
      state.frame = k;
      mark();
      redraw();
    });
    buttons.appendChild(b);
  });
  function mark() {
    var bs = buttons.getElementsByTagName("button");
    for (var i = 0; i < bs.length; i++) { bs[i].className = i === state.frame ? "on" : ""; }
  }
  var viewButtons = document.querySelectorAll(".viewer-controls button[data-view]");
  for (var j = 0; j < viewButtons.length; j++) {
    viewButtons[j].addEventListener("click", function (e) {
      var v = views[e.currentTarget.getAttribute("data-view")];
      state.yaw = v[0];
      state.tilt = v[1];
      state.zoom = 1;
      redraw();
    });
  }
  var drag = null;
  canvas.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, yaw: state.yaw, tilt: state.tilt };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) { return; }
    state.yaw = drag.yaw + (e.clientX - drag.x) * 0.01;
    state.tilt = Math.max(-Math.PI, Math.min(Math.PI, drag.tilt - (e.clientY - drag.y) * 0.01));
    redraw();
  });
  canvas.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("pointercancel", function () { drag = null; });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    state.zoom = Math.max(0.2, Math.min(8, state.zoom * Math.exp(-e.deltaY * 0.001)));
    redraw();
  }, { passive: false });
  mark();
  draw();
})();
