// The dashboard page: polls /api/summary (plots, tables, health) and /api/frame (the frame on
// show), draws everything on canvases. No libraries: the machine that serves it may be offline.
"use strict";
const $ = (id) => document.getElementById(id);
let summary = null, shown = null, image = null, imageFrame = null, framesShown = 0;

function fmt(v, digits = 1) { return v === null || v === undefined ? "–" : Number(v).toFixed(digits); }

function linePlot(canvas, points, opts = {}) {
  const ctx = canvas.getContext("2d"), w = canvas.width, h = canvas.height, pad = 36;
  ctx.clearRect(0, 0, w, h);
  const pts = points.filter((p) => p[1] !== null);
  canvas.dataset.points = String(pts.length);
  canvas.dataset.lastX = pts.length ? String(pts[pts.length - 1][0]) : "";  // how far the plot reaches
  if (pts.length < 2) { ctx.fillStyle = "#999"; ctx.fillText("waiting for results", pad, h / 2); return; }
  let x0 = pts[0][0], x1 = pts[pts.length - 1][0], y0 = Infinity, y1 = -Infinity;
  for (const p of pts) { y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]); }
  if (opts.zeroBased) y0 = 0;
  if (y1 - y0 < 1e-9) y1 = y0 + 1;
  if (x1 === x0) x1 = x0 + 1;
  const X = (x) => pad + (x - x0) / (x1 - x0) * (w - pad - 8), Y = (y) => h - pad + 8 - (y - y0) / (y1 - y0) * (h - pad);
  ctx.strokeStyle = "#ccc"; ctx.fillStyle = "#555"; ctx.font = "11px sans-serif";
  for (let i = 0; i <= 4; i++) {
    const y = y0 + (y1 - y0) * i / 4;
    ctx.beginPath(); ctx.moveTo(pad, Y(y)); ctx.lineTo(w - 8, Y(y)); ctx.stroke();
    ctx.fillText(y.toFixed(y1 - y0 > 20 ? 0 : 1), 2, Y(y) + 4);
  }
  ctx.fillText(String(x0), pad, h - 4); ctx.fillText(String(x1), w - 60, h - 4);
  ctx.strokeStyle = opts.color || "#1565c0"; ctx.lineWidth = 1.5; ctx.beginPath();
  pts.forEach((p, i) => (i ? ctx.lineTo(X(p[0]), Y(p[1])) : ctx.moveTo(X(p[0]), Y(p[1]))));
  ctx.stroke();
  if (shown) {  // where the frame on show is
    ctx.strokeStyle = "#ff9800"; ctx.beginPath(); ctx.moveTo(X(shown.video_frame), 8); ctx.lineTo(X(shown.video_frame), h - pad + 8); ctx.stroke();
  }
}

function drawSkeleton(ctx, flat, bones, color, sx, sy) {
  const pt = (j) => (flat[2 * j] === null || flat[2 * j + 1] === null ? null : [flat[2 * j] * sx, flat[2 * j + 1] * sy]);
  ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 3;
  for (const [a, b] of bones) {
    const p = pt(a), q = pt(b);
    if (p && q) { ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke(); }
  }
  for (let j = 0; j < flat.length / 2; j++) { const p = pt(j); if (p) { ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 7); ctx.fill(); } }
}

function drawVideo() {
  const c = $("video"), ctx = c.getContext("2d");
  ctx.fillStyle = "#222"; ctx.fillRect(0, 0, c.width, c.height);
  let sx = 1, sy = 1;
  if (image && image.naturalWidth) {
    ctx.drawImage(image, 0, 0, c.width, c.height);
    sx = c.width / image.naturalWidth; sy = c.height / image.naturalHeight;
  } else if (summary && summary.image_size) {
    sx = c.width / summary.image_size[0]; sy = c.height / summary.image_size[1];
  }
  if (!shown) return;
  const bones = summary ? summary.bones : [];
  drawSkeleton(ctx, shown.detected, bones, "#ff1744", sx, sy);
  drawSkeleton(ctx, shown.projected, bones, "#00c853", sx, sy);
  ctx.fillStyle = "#fff"; ctx.font = "20px sans-serif";
  ctx.fillText(`frame ${shown.video_frame}  mocap ${shown.mocap_time_s.toFixed(2)} s`, 12, 28);
}

function renderSummary() {
  const s = summary;
  $("source").textContent = `${s.mode}: ${s.source}`;
  $("state").textContent = s.status ? `state ${s.status.state}, lag ${s.status.lag_frames} frames` : "";
  const banner = $("banner");
  if (s.daemon && !s.daemon.alive) {
    banner.style.display = "block"; banner.textContent = s.daemon.message;
    banner.className = s.daemon.status_age_s === null ? "waiting" : "";
  } else banner.style.display = "none";
  linePlot($("warp"), s.warp);
  linePlot($("error"), s.error, { color: "#c62828", zeroBased: true });
  $("joints").tBodies[0].innerHTML = s.per_joint.map((j) =>
    `<tr><td>${j.joint}</td><td>${fmt(j.mean_px)} ± ${fmt(j.sd_px)}</td><td>${fmt(j.located_pct)}</td></tr>`).join("");
  const rows = [["results", `${s.frames} frames (${s.results_received} received, ${s.gaps} gaps, ${s.restarts} daemon restarts)`]];
  if (s.status) {
    for (const st of s.status.streams)
      rows.push([`${st.name}`, `${fmt(st.rate_hz)} Hz, ${st.received} received, ${st.dropped} dropped, ${st.reordered} reordered, ${st.rejected} rejected${st.stalled ? ", stalled" : ""}`]);
    for (const l of s.status.latencies) rows.push([`latency ${l.name}`, `p50 ${fmt(l.p50_ms, 2)} ms, p99 ${fmt(l.p99_ms, 2)} ms`]);
    rows.push(["sync confidence", fmt(s.status.sync_confidence, 2)]);
    rows.push(["camera uncertainty", `${fmt(s.status.camera_rotation_sd_deg, 2)}°, ${fmt(s.status.camera_position_sd_m * 100, 1)} cm`]);
    rows.push(["recording", s.status.recording ? s.status.recording_path : "off"]);
    if (s.status.message) rows.push(["daemon says", s.status.message]);
  }
  $("health").tBodies[0].innerHTML = rows.map((r) => `<tr><td>${r[0]}</td><td style="text-align:left">${r[1]}</td></tr>`).join("");
  const scrub = $("scrub");
  if (s.first !== null) { scrub.min = s.first; scrub.max = s.last; }
  if (s.mode === "recording" && s.first !== null && !renderSummary.started) {  // a recording opens at its start
    renderSummary.started = true;
    $("follow").checked = false;
    $("follow").parentElement.style.display = "none";
    showFrame(s.first);
  }
}

async function fetchJson(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) throw new Error(`${url}: ${r.status}`);
  return r.json();
}

async function showFrame(index) {
  const f = await fetchJson(index === null ? "/api/frame" : `/api/frame?index=${index}`);
  if (!f) return;
  shown = f; framesShown++;
  document.body.dataset.framesShown = String(framesShown);
  $("frame-label").textContent = `frame ${f.video_frame}`;
  if ($("follow").checked) $("scrub").value = f.video_frame;
  if (f.image_frame !== null && f.image_frame !== imageFrame) {
    const img = new Image();
    img.onload = () => { image = img; imageFrame = f.image_frame; document.body.dataset.imageFrame = String(imageFrame); drawVideo(); };
    img.src = `/api/image?index=${f.image_frame}&t=${Date.now()}`;
  }
  drawVideo();
}

async function pollSummary() {
  try { summary = await fetchJson("/api/summary"); renderSummary(); }
  catch (e) { const b = $("banner"); b.style.display = "block"; b.className = ""; b.textContent = `the dashboard server is gone (${e.message})`; }
  setTimeout(pollSummary, summary && summary.mode === "recording" ? 3000 : 1000);
}

async function pollFrame() {
  try { if ($("follow").checked) await showFrame(null); } catch (e) { /* shown by the summary poll */ }
  setTimeout(pollFrame, 150);  // about 7 frames a second on show, whatever the input rate
}

$("scrub").addEventListener("input", () => { $("follow").checked = false; showFrame(Number($("scrub").value)); });
pollSummary();
pollFrame();
