-- report.lua: the done() hook shared by the wrk scripts of http-bench.sh.
-- Prints one line "@@wrk {json}" that the shell script parses: requests,
-- requests per second, latency percentiles (microseconds) and every error
-- counter wrk keeps (status = responses with a status above 399).
function done(summary, latency, requests)
   local e = summary.errors
   io.write(string.format(
      '@@wrk {"requests":%d,"duration_us":%d,"rps":%.1f,' ..
      '"p50_us":%d,"p90_us":%d,"p99_us":%d,"max_us":%d,' ..
      '"status":%d,"connect":%d,"read":%d,"write":%d,"timeout":%d}\n',
      summary.requests, summary.duration,
      summary.requests / (summary.duration / 1e6),
      latency:percentile(50), latency:percentile(90),
      latency:percentile(99), latency.max,
      e.status, e.connect, e.read, e.write, e.timeout))
end
