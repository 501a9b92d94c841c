// comicpass: progress of a sequence on stderr (internal).
#pragma once

#include <chrono>
#include <iostream>
#include <mutex>
#include <string>
#include <unistd.h>

#include <fmt/format.h>

#include <comicpass/render.h>

namespace comicpass {

// Every line comicpass prints on stderr during a run goes through here, so
// that a progress bar being drawn is cleared first, whichever thread
// prints (a warning from a frame in flight).
class StderrLines {
public:
    static void print(const std::string& line)
    {
        const std::lock_guard<std::mutex> lock(mutex());
        if (drawn())
            std::cerr << "\r\033[K";
        std::cerr << line << "\n";
        drawn() = false;
    }
    static void draw(const std::string& bar)
    {
        const std::lock_guard<std::mutex> lock(mutex());
        std::cerr << "\r" << bar << std::flush;
        drawn() = true;
    }
    static void end_bar()
    {
        const std::lock_guard<std::mutex> lock(mutex());
        if (drawn())
            std::cerr << "\n";
        drawn() = false;
    }

private:
    static std::mutex& mutex()
    {
        static std::mutex m;
        return m;
    }
    static bool& drawn()
    {
        static bool d = false;
        return d;
    }
};

// Progress on stderr: a bar on a terminal, one line per frame otherwise
// (farm logs), nothing with --quiet.
class Progress {
public:
    Progress(int total, bool quiet, bool verbose)
        : m_total(total), m_quiet(quiet), m_verbose(verbose),
          m_tty(::isatty(STDERR_FILENO)),
          m_start(std::chrono::steady_clock::now())
    {
    }
    void done(const FrameJob& job, const FrameReport& r, int n)
    {
        if (m_quiet)
            return;
        if (m_tty && !m_verbose)
            return bar(n);
        std::string line =
            fmt::format("comicpass: [{}/{}] frame {}: wrote {} ({:.2f} s)", n,
                        m_total, job.frame, job.output, r.seconds);
        if (m_verbose) {
            line += fmt::format(" decode {:.3f}s", r.decode_seconds);
            for (const auto& [pass, secs] : r.pass_seconds)
                line += fmt::format(" {} {:.3f}s", pass, secs);
        }
        print(line);
        // The scale once, and again where a frame of another size changes it.
        if (m_verbose && r.drawn_scale != m_drawn_scale) {
            m_drawn_scale = r.drawn_scale;
            print("comicpass:   scale: " + m_drawn_scale);
        }
    }
    void skipped(const FrameJob& job, int n)
    {
        if (m_quiet)
            return;
        if (m_tty && !m_verbose)
            return bar(n);
        print(fmt::format("comicpass: [{}/{}] frame {}: {} exists, skipped", n,
                          m_total, job.frame, job.output));
    }
    void failed(const FrameJob&, const std::string& error, int n)
    {
        // Errors are printed even with --quiet.
        print("comicpass: " + error);
        if (m_tty && !m_quiet && !m_verbose)
            bar(n);
    }
    void finish() { StderrLines::end_bar(); }

private:
    void print(const std::string& line) { StderrLines::print(line); }
    void bar(int n)
    {
        double secs = std::chrono::duration<double>(
                          std::chrono::steady_clock::now() - m_start)
                          .count();
        double fps = secs > 0 ? n / secs : 0;
        int eta = fps > 0 ? int((m_total - n) / fps + 0.5) : 0;
        const int width = 30;
        int fill = m_total ? width * n / m_total : width;
        StderrLines::draw(fmt::format(
            "comicpass: [{}{}] {}/{} frames  {:.2f} fps  ETA {}:{:02d}",
            std::string(size_t(fill), '='),
            std::string(size_t(width - fill), ' '), n, m_total, fps, eta / 60,
            eta % 60));
    }
    int m_total;
    bool m_quiet, m_verbose, m_tty;
    std::string m_drawn_scale;
    std::chrono::steady_clock::time_point m_start;
};

} // namespace comicpass
