// Test the Flamenco job compiler with a minimal stand-in for Flamenco's
// documented `author` API (author.Task, author.Command, job.addTask).
//   node tests/farm/test_flamenco.js farm/comicpass.js
const assert = require("assert");
const path = require("path");

const tasks = [];
global.author = {
    Task(name, type) {
        const t = { name, type, commands: [], addCommand(c) { this.commands.push(c); } };
        return t;
    },
    Command(type, params) { return { type, params }; },
};
const { JOB_TYPE, compileJob, chunkFrames, expandFrames } = require(path.resolve(process.argv[2]));

function compile(settings) {
    tasks.length = 0;
    const defaults = {};
    for (const s of JOB_TYPE.settings) if ("default" in s) defaults[s.key] = s.default;
    compileJob({ settings: { ...defaults, ...settings }, addTask(t) { tasks.push(t); } });
    return tasks.slice();
}

// Frame lists.
assert.deepStrictEqual(expandFrames("1-5"), [1, 2, 3, 4, 5]);
assert.deepStrictEqual(expandFrames("1-9x4"), [1, 5, 9]);
assert.deepStrictEqual(expandFrames("3-1"), [3, 2, 1]);
assert.deepStrictEqual(expandFrames("1,5,10-12"), [1, 5, 10, 11, 12]);
assert.throws(() => expandFrames("1-x"));

// Chunking: even, uneven, stepped, lists.
assert.deepStrictEqual(chunkFrames("1-100", 25), ["1-25", "26-50", "51-75", "76-100"]);
assert.deepStrictEqual(chunkFrames("1-23", 10), ["1-10", "11-20", "21-23"]);
assert.deepStrictEqual(chunkFrames("1-10x2", 3), ["1,3,5", "7,9"]);
assert.deepStrictEqual(chunkFrames("1,2,3,7,8", 10), ["1-3,7-8"]);

// Every frame lands in exactly one chunk.
const all = chunkFrames("1-240", 7).flatMap((c) => expandFrames(c));
assert.deepStrictEqual(all, expandFrames("1-240"));

// Generated commands.
const t = compile({ input: "/shots/010/render.####.exr", output: "/shots/010/comic.####.png",
                    frames: "1-25", chunk_size: 10, look: "print", threads: 2,
                    extra_args: "--masks  --keep-going" });
assert.strictEqual(t.length, 3);
assert.strictEqual(t[0].name, "comicpass-1-10");
assert.strictEqual(t[0].commands.length, 1);
assert.strictEqual(t[0].commands[0].type, "exec");
assert.strictEqual(t[0].commands[0].params.exe, "comicpass");
assert.deepStrictEqual(t[2].commands[0].params.args,
    ["/shots/010/render.####.exr", "--frames", "21-25", "--frames-clamp", "-o",
     "/shots/010/comic.####.png", "--look", "print", "--threads", "2", "--masks", "--keep-going"]);
assert.throws(() => compile({ input: "", output: "x.####.png", frames: "1-2" }));

console.log(`flamenco job compiler: ${t.length} tasks, all checks passed`);
