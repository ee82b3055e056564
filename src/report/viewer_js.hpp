// The page's 3-D viewer: a small hand-written WebGL 1 program (no library) that draws the
// meshes of <script id="mesh-data" type="application/json"> and turns them with the mouse
// (drag: rotate, wheel: zoom, double-click: reset). Plain text, inlined into report.html.
#pragma once

namespace coxa::report {

inline constexpr const char* kViewerJs = R"JS(
(function () {
  'use strict';
  var canvas = document.getElementById('viewer-canvas');
  var status = document.getElementById('viewer-status');
  var data = JSON.parse(document.getElementById('mesh-data').textContent);
  var gl = null;
  try { gl = canvas.getContext('webgl', {antialias: true}) || canvas.getContext('experimental-webgl'); } catch (e) { gl = null; }
  if (!gl) { status.textContent = 'This browser offers no WebGL: the 3-D view is not available (the figures below do not need it).'; return; }
  function decode(b64, Type) {
    var s = atob(b64), n = s.length, buf = new ArrayBuffer(n), u8 = new Uint8Array(buf);
    for (var i = 0; i < n; ++i) u8[i] = s.charCodeAt(i);
    return new Type(buf);
  }
  var ext = gl.getExtension('OES_element_index_uint');
  var vs = 'attribute vec3 p; attribute vec3 n; attribute vec3 c; uniform mat4 mv; uniform mat4 pr;' +
           'varying vec3 vn; varying vec3 vc; void main() { vec4 q = mv * vec4(p, 1.0);' +
           'vn = mat3(mv) * n; vc = c; gl_Position = pr * q; }';
  var fs = 'precision mediump float; varying vec3 vn; varying vec3 vc; uniform float alpha;' +
           'void main() { vec3 l = normalize(vec3(0.3, 0.5, 1.0)); float d = abs(dot(normalize(vn), l));' +
           'gl_FragColor = vec4(vc * (0.35 + 0.65 * d), alpha); }';
  function shader(type, src) { var s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; }
  var prog = gl.createProgram();
  gl.attachShader(prog, shader(gl.VERTEX_SHADER, vs));
  gl.attachShader(prog, shader(gl.FRAGMENT_SHADER, fs));
  gl.linkProgram(prog);
  gl.useProgram(prog);
  var loc = {p: gl.getAttribLocation(prog, 'p'), n: gl.getAttribLocation(prog, 'n'), c: gl.getAttribLocation(prog, 'c'),
             mv: gl.getUniformLocation(prog, 'mv'), pr: gl.getUniformLocation(prog, 'pr'), alpha: gl.getUniformLocation(prog, 'alpha')};
  var meshes = data.meshes.map(function (m) {
    var pos = decode(m.positions, Float32Array), idx = decode(m.indices, Uint32Array);
    var nv = pos.length / 3, nrm = new Float32Array(pos.length), col = new Float32Array(pos.length);
    for (var t = 0; t < idx.length; t += 3) {
      var a = idx[t] * 3, b = idx[t + 1] * 3, c = idx[t + 2] * 3;
      var ux = pos[b] - pos[a], uy = pos[b + 1] - pos[a + 1], uz = pos[b + 2] - pos[a + 2];
      var wx = pos[c] - pos[a], wy = pos[c + 1] - pos[a + 1], wz = pos[c + 2] - pos[a + 2];
      var nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
      [a, b, c].forEach(function (k) { nrm[k] += nx; nrm[k + 1] += ny; nrm[k + 2] += nz; });
    }
    if (m.colors) {
      var cb = decode(m.colors, Uint8Array);
      for (var i = 0; i < col.length; ++i) col[i] = cb[i] / 255;
    } else {
      for (var v = 0; v < nv; ++v) { col[3 * v] = m.color[0]; col[3 * v + 1] = m.color[1]; col[3 * v + 2] = m.color[2]; }
    }
    function buffer(arr, target) { var b = gl.createBuffer(); gl.bindBuffer(target, b); gl.bufferData(target, arr, gl.STATIC_DRAW); return b; }
    var small = !ext && nv < 65536;
    return {name: m.name, group: m.group, alpha: m.alpha || 1.0, count: idx.length,
            p: buffer(pos, gl.ARRAY_BUFFER), n: buffer(nrm, gl.ARRAY_BUFFER), c: buffer(col, gl.ARRAY_BUFFER),
            i: buffer(small ? new Uint16Array(idx) : idx, gl.ELEMENT_ARRAY_BUFFER), type: small || !ext ? gl.UNSIGNED_SHORT : gl.UNSIGNED_INT,
            ok: ext || nv < 65536};
  });
  var yaw = 0, pitch = 0, zoom = 1, drag = null;
  function mul(a, b) { var r = new Float32Array(16); for (var i = 0; i < 4; ++i) for (var j = 0; j < 4; ++j) {
    var s = 0; for (var k = 0; k < 4; ++k) s += a[k * 4 + j] * b[i * 4 + k]; r[i * 4 + j] = s; } return r; }
  function rotX(t) { var c = Math.cos(t), s = Math.sin(t); return new Float32Array([1,0,0,0, 0,c,s,0, 0,-s,c,0, 0,0,0,1]); }
  function rotY(t) { var c = Math.cos(t), s = Math.sin(t); return new Float32Array([c,0,-s,0, 0,1,0,0, s,0,c,0, 0,0,0,1]); }
  // Hip frame (x lateral, y anterior, z superior) -> view (x right, y up, z toward the eye):
  // the start is the lateral view (anterior to the right, superior up).
  var base = new Float32Array([0,0,1,0, 1,0,0,0, 0,1,0,0, 0,0,0,1]);
  function visible(m) {
    var box = document.getElementById('show-' + m.group);
    if (box && !box.checked) return false;
    var stage = document.querySelector('input[name=stage]:checked');
    if (m.name.indexOf('_before') > 0 && stage && stage.value !== 'before') return false;
    if (m.name.indexOf('_optimum') > 0 && stage && stage.value !== 'optimum') return false;
    return true;
  }
  function draw() {
    var w = canvas.width, h = canvas.height, r = data.radius_mm;
    gl.viewport(0, 0, w, h);
    gl.clearColor(1, 1, 1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    var dist = 3.2 * r / zoom;
    var mv = mul(rotX(pitch), mul(rotY(yaw), base));
    mv[14] = -dist;
    var f = 1 / Math.tan(0.35), near = Math.max(1, dist - 3 * r), far = dist + 3 * r, asp = w / h;
    var pr = new Float32Array([f / asp,0,0,0, 0,f,0,0, 0,0,(far + near) / (near - far),-1, 0,0,2 * far * near / (near - far),0]);
    gl.uniformMatrix4fv(loc.mv, false, mv);
    gl.uniformMatrix4fv(loc.pr, false, pr);
    var order = meshes.filter(function (m) { return m.ok && visible(m); });
    order.sort(function (a, b) { return b.alpha - a.alpha; });  // opaque first
    order.forEach(function (m) {
      if (m.alpha < 1) { gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA); gl.depthMask(false); }
      else { gl.disable(gl.BLEND); gl.depthMask(true); }
      gl.uniform1f(loc.alpha, m.alpha);
      [['p', m.p], ['n', m.n], ['c', m.c]].forEach(function (a) {
        gl.bindBuffer(gl.ARRAY_BUFFER, a[1]); gl.enableVertexAttribArray(loc[a[0]]);
        gl.vertexAttribPointer(loc[a[0]], 3, gl.FLOAT, false, 0, 0);
      });
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, m.i);
      gl.drawElements(gl.TRIANGLES, m.count, m.type, 0);
    });
    gl.depthMask(true);
  }
  canvas.addEventListener('mousedown', function (e) { drag = {x: e.clientX, y: e.clientY, yaw: yaw, pitch: pitch}; e.preventDefault(); });
  window.addEventListener('mouseup', function () { drag = null; });
  window.addEventListener('mousemove', function (e) {
    if (!drag) return;
    yaw = drag.yaw + (e.clientX - drag.x) * 0.01;
    pitch = Math.max(-1.57, Math.min(1.57, drag.pitch + (e.clientY - drag.y) * 0.01));
    draw();
  });
  canvas.addEventListener('wheel', function (e) { zoom *= Math.exp(-e.deltaY * 0.001); zoom = Math.max(0.3, Math.min(8, zoom)); draw(); e.preventDefault(); }, {passive: false});
  canvas.addEventListener('dblclick', function () { yaw = 0; pitch = 0; zoom = 1; draw(); });
  Array.prototype.forEach.call(document.querySelectorAll('#viewer-controls input'), function (i) { i.addEventListener('change', draw); });
  status.textContent = 'drag to turn, wheel to zoom, double-click to reset (starts in the lateral view: anterior right, superior up)';
  draw();
})();
)JS";

}  // namespace coxa::report
