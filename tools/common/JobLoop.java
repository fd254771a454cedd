/*
 * kcf's Java tools: one run per JVM, or many runs in one JVM (--serve), and the JSON they print.
 *
 * Compiled together with each tool (kcf.validate.java.compile_tool); it uses no OWL API class, so the tools
 * built against the OWL API 5 and against HermiT's OWL API 3 share it.
 *
 * One run:  java ... TOOL ARG...
 *   A usage error prints "TOOL: message" and the usage on stderr and exits 3; any other failure prints
 *   "TOOL: Exception: message" and exits 1.
 * Serve:    java ... TOOL --serve
 *   Reads one job a line on stdin (its arguments separated by tabs), runs it as one run would, and prints
 *   {"kind":"end"} after the job's own lines. A failed job prints {"kind":"job-error","usage":true|false,
 *   "message":...} before its end line instead of exiting; the loop ends at the end of stdin. Start-up and
 *   class loading are paid once for all the jobs (kcf validate run on many folders in one process).
 */

import java.io.BufferedReader;
import java.io.IOException;
import java.io.InputStreamReader;
import java.nio.charset.StandardCharsets;

public final class JobLoop {

    /** The line that ends each job's output in serve mode. */
    public static final String END = "{\"kind\":\"end\"}";

    /** One run of a tool, on its command-line arguments. */
    public interface Job {
        void run(String[] args) throws Exception;
    }

    /** A usage error: exit 3 in one run, a job-error with "usage":true in serve mode. */
    public static final class UsageError extends RuntimeException {
        private static final long serialVersionUID = 1L;

        public UsageError(String message) {
            super(message);
        }
    }

    private JobLoop() {
    }

    /** The tool's main: one run, or the serve loop when the only argument is --serve. */
    public static void main(String name, String usage, String[] args, Job job) {
        if (args.length == 1 && args[0].equals("--serve")) {
            serve(job);
            return;
        }
        try {
            job.run(args);
        } catch (UsageError error) {
            System.out.flush();
            System.err.println(name + ": " + error.getMessage());
            System.err.println("usage: " + usage);
            System.exit(3);
        } catch (Exception error) {
            System.out.flush();
            System.err.println(name + ": " + error.getClass().getSimpleName() + ": "
                    + String.valueOf(error.getMessage()).strip());
            System.exit(1);
        }
        System.out.flush();
    }

    private static void serve(Job job) {
        BufferedReader in = new BufferedReader(new InputStreamReader(System.in, StandardCharsets.UTF_8));
        try {
            for (String line = in.readLine(); line != null; line = in.readLine()) {
                String[] args = line.isEmpty() ? new String[0] : line.split("\t", -1);
                try {
                    job.run(args);
                } catch (UsageError error) {
                    System.out.println(jobError(true, error.getMessage()));
                } catch (Exception | StackOverflowError error) {
                    System.out.println(jobError(false, error.getClass().getSimpleName() + ": "
                            + String.valueOf(error.getMessage()).strip()));
                }
                System.out.println(END);
                System.out.flush();
            }
        } catch (IOException error) {
            System.err.println("serve: cannot read the next job: " + error.getMessage());
            System.exit(1);
        }
    }

    private static String jobError(boolean usage, String message) {
        return "{\"kind\":\"job-error\",\"usage\":" + usage + ",\"message\":" + json(message) + "}";
    }

    /** A JSON list of strings. */
    public static String jsonList(Iterable<String> items) {
        StringBuilder out = new StringBuilder("[");
        for (String item : items) {
            out.append(out.length() > 1 ? "," : "").append(json(item));
        }
        return out.append(']').toString();
    }

    /** A JSON string literal. */
    public static String json(String text) {
        StringBuilder out = new StringBuilder("\"");
        for (char c : text.toCharArray()) {
            switch (c) {
                case '"': out.append("\\\""); break;
                case '\\': out.append("\\\\"); break;
                case '\n': out.append("\\n"); break;
                case '\r': out.append("\\r"); break;
                case '\t': out.append("\\t"); break;
                default:
                    if (c < 0x20) {
                        out.append(String.format("\\u%04x", (int) c));
                    } else {
                        out.append(c);
                    }
            }
        }
        return out.append('"').toString();
    }
}
