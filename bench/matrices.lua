-- matrices.lua: POST a different `matrices` vehicle on every request, so
-- that every one misses the daemon's decomposition cache.
--   wrk -s bench/matrices.lua URL -- TEMPLATE_FILE BASE
-- TEMPLATE_FILE is a request document holding the placeholder @MASS0@ once
-- (http-bench.sh writes it: a 50-DOF chain); each request puts there
-- 1000.NNNNNNNNN with NNNNNNNNN = BASE + 64 * n + thread, n counting the
-- thread's requests, so no two requests of a run (nor of two runs with
-- different BASEs) carry the same mass, hence the same vehicle_id.
local dir = debug.getinfo(1, "S").source:match("^@(.*/)") or "./"
dofile(dir .. "report.lua")

local threads = 0
function setup(thread) -- in wrk's main state, once per thread
   thread:set("thread_index", threads)
   threads = threads + 1
end

local prefix, suffix, k, headers
function init(args)
   local f = assert(io.open(args[1], "rb"), "cannot open " .. tostring(args[1]))
   local doc = f:read("*a")
   f:close()
   local at = assert(doc:find("@MASS0@", 1, true), "no @MASS0@ in template")
   prefix = doc:sub(1, at - 1)
   suffix = doc:sub(at + #"@MASS0@")
   k = tonumber(args[2] or "0") + (thread_index or 0)
   headers = { ["Content-Type"] = "application/json" }
end

function request()
   local body = prefix .. string.format("1000.%09d", k) .. suffix
   k = k + 64
   return wrk.format("POST", "/coefficients", headers, body)
end
