-- wrk script for vigil_service_bench: POSTs the JSON body in the file named by the first script
-- argument (wrk ... URL -- BODY_FILE) and prints one parsable summary line when done.
function init(args)
  local f = assert(io.open(args[1], "rb"))
  wrk.method = "POST"
  wrk.body = f:read("*a")
  wrk.headers["Content-Type"] = "application/json"
  f:close()
end

function done(summary, latency, requests)
  local e = summary.errors
  io.write(string.format("WRK_RESULT requests=%d duration_us=%d p50_us=%.1f p99_us=%.1f max_us=%.1f errors=%d\n",
                         summary.requests, summary.duration, latency:percentile(50), latency:percentile(99),
                         latency.max, e.connect + e.read + e.write + e.status + e.timeout))
end
