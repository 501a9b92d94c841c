// SPDX-License-Identifier: Apache-2.0
// Flamenco 3 custom job type: run comicpass over a frame range, one task
// per chunk of frames. Copy this file into the Flamenco Manager's
// `scripts/` folder; it appears as "Comicpass" in the job types.
//
// Each task runs
//   comicpass INPUT --frames START-END --frames-clamp -o OUTPUT [--look L] ...
// so the last chunk may overshoot the shot without failing.

const JOB_TYPE = {
    label: "Comicpass",
    description: "Comic-book frames from multi-layer EXR G-buffers",
    settings: [
        { key: "input", type: "string", subtype: "file_path", required: true,
          description: "Input sequence pattern, e.g. /shots/010/render.####.exr" },
        { key: "output", type: "string", subtype: "file_path", required: true,
          description: "Output pattern, e.g. /shots/010/comic.####.png" },
        { key: "frames", type: "string", required: true,
          description: "Frames to render, e.g. 1-240 or 1-240x2" },
        { key: "chunk_size", type: "int32", default: 10, required: true,
          description: "Frames per task" },
        { key: "look", type: "string", default: "comic",
          description: "Built-in look or look file" },
        { key: "threads", type: "int32", default: 0,
          description: "Threads per frame (0: comicpass decides)" },
        { key: "extra_args", type: "string", default: "",
          description: "More comicpass arguments, space separated" },
        { key: "executable", type: "string", default: "comicpass",
          description: "Path of the comicpass executable on the workers" },
    ],
};

// Expand an oiiotool/Flamenco frame list ("1-10", "1-10x2", "1,5,10-20",
// "20-1") into frame numbers, in order.
function expandFrames(spec) {
    const frames = [];
    for (const part of String(spec).split(",")) {
        const p = part.trim();
        if (p === "") continue;
        const m = p.match(/^(-?\d+)(?:-(-?\d+)(?:x(\d+))?)?$/);
        if (!m) throw new Error(`comicpass job: bad frame range '${p}'`);
        const start = parseInt(m[1], 10);
        const end = m[2] === undefined ? start : parseInt(m[2], 10);
        const step = m[3] === undefined ? 1 : parseInt(m[3], 10);
        if (step < 1) throw new Error(`comicpass job: bad step in '${p}'`);
        const dir = end >= start ? 1 : -1;
        for (let f = start; dir > 0 ? f <= end : f >= end; f += dir * step) frames.push(f);
    }
    return frames;
}

// Group frames into chunks of consecutive runs, each at most `size`
// frames, written back as comicpass --frames lists.
function chunkFrames(spec, size) {
    const frames = expandFrames(spec);
    const chunks = [];
    for (let i = 0; i < frames.length; i += size) {
        const group = frames.slice(i, i + size);
        // Compress consecutive runs: 1,2,3,7 -> "1-3,7".
        const parts = [];
        let runStart = group[0], prev = group[0];
        for (let k = 1; k <= group.length; k++) {
            const f = group[k];
            if (k < group.length && f === prev + 1) { prev = f; continue; }
            parts.push(runStart === prev ? `${runStart}` : `${runStart}-${prev}`);
            runStart = prev = f;
        }
        chunks.push(parts.join(","));
    }
    return chunks;
}

function compileJob(job) {
    const s = job.settings;
    if (!s.input || !s.output) throw new Error("comicpass job: input and output are required");
    const size = Math.max(1, s.chunk_size | 0);
    for (const chunk of chunkFrames(s.frames, size)) {
        const args = [s.input, "--frames", chunk, "--frames-clamp", "-o", s.output];
        if (s.look) args.push("--look", s.look);
        if (s.threads > 0) args.push("--threads", String(s.threads));
        if (s.extra_args) args.push(...String(s.extra_args).split(/\s+/).filter((a) => a));
        const task = author.Task(`comicpass-${chunk}`, "misc");
        task.addCommand(author.Command("exec", { exe: s.executable || "comicpass", args: args }));
        job.addTask(task);
    }
}

// For tests under Node.js; Flamenco ignores this.
if (typeof module !== "undefined") module.exports = { JOB_TYPE, compileJob, chunkFrames, expandFrames };
