-- soak.lua: the request mix of `make soak` (bench/soak.sh).
--   wrk -s bench/soak.lua URL -- SEED
-- Every request is drawn at random (per thread, from SEED) among kinds:
--
--   miss    a rigid body on 2 to 4 axles with random masses, stiffnesses
--           and positions: a new vehicle nearly every time, so a cache miss,
--           and in a small cache an eviction
--   hot     one of 8 fixed quarter cars: mostly hits, sometimes evicted
--   curves  a hot quarter car with b/v and speed curves of 1000 points each
--           (an answer of about 200 kB)
--   and nine invalid requests, each with the one answer it must get:
--   malformed (400 malformed-json), route (404 not-found), method (405
--   method-not-allowed), media (415 unsupported-media-type), unknown (404
--   unknown-vehicle), symmetric (422 not-symmetric), mass (422
--   mass-not-positive-definite), mechanism (422
--   stiffness-not-positive-definite), speed (422 invalid-request), limit
--   (422 limit-exceeded).
--
-- wrk does not tell which request a response answers, so each response is
-- classified by what it says (status, problem type, cache hit or miss)
-- into the kind that must have produced it; a response that fits no kind
-- is counted as "unexpected".  done() prints report.lua's "@@wrk" line and
-- one "@@soak {json}" line: per kind, the requests sent and the responses
-- of that kind received; per status, the responses.  A kind may have up to
-- one request per connection more sent than answered (those in flight when
-- wrk stops); bench/soak.sh checks that.
local dir = debug.getinfo(1, "S").source:match("^@(.*/)") or "./"
dofile(dir .. "report.lua")
local report_done = done

local KINDS = { "miss", "hot", "curves", "malformed", "route", "method",
                "media", "unknown", "symmetric", "mass", "mechanism", "speed",
                "limit" }
-- Weights out of 1000: 60 % misses, 15 % hits, 3 % large curves, the rest
-- (22 %) spread over the invalid kinds.
local WEIGHT = { miss = 600, hot = 150, curves = 30, malformed = 22,
                 route = 22, method = 22, media = 22, unknown = 22,
                 symmetric = 22, mass = 22, mechanism = 22, speed = 22,
                 limit = 22 }
-- The kind a response belongs to, from "status type" (problems) or
-- "200 hit|miss|curves".
local CLASS = {
   ["200 miss"] = "miss", ["200 hit"] = "hot", ["200 curves"] = "curves",
   ["400 malformed-json"] = "malformed", ["404 not-found"] = "route",
   ["405 method-not-allowed"] = "method",
   ["415 unsupported-media-type"] = "media",
   ["404 unknown-vehicle"] = "unknown", ["422 not-symmetric"] = "symmetric",
   ["422 mass-not-positive-definite"] = "mass",
   ["422 stiffness-not-positive-definite"] = "mechanism",
   ["422 invalid-request"] = "speed", ["422 limit-exceeded"] = "limit",
}

local threads = {}
function setup(thread) -- in wrk's main state, once per thread
   thread:set("thread_index", #threads)
   table.insert(threads, thread)
end

local JSON = { ["Content-Type"] = "application/json" }
local TEXT = { ["Content-Type"] = "text/plain" }
local ROAD = '"irregularity":{"shape":"cosine","depth":0.01,"width":1.2},'
local QC = '{"model":"quarter_car","sprung_mass":%d,"unsprung_mass":4000,' ..
   '"suspension_stiffness":8e6,"tire_stiffness":2.4e7}'
local fixed = {} -- kind -> a request that never changes
local cumulative = {}
sent, got, status = {}, {}, {} -- read by done() through thread:get

local function post(body, headers)
   return wrk.format("POST", "/coefficients", headers or JSON, body)
end

function init(args)
   math.randomseed(tonumber(args[1] or "1") * 64 + (thread_index or 0))
   local acc = 0
   for _, k in ipairs(KINDS) do
      acc = acc + WEIGHT[k]
      table.insert(cumulative, { acc, k })
      sent[k], got[k] = 0, 0
   end
   got.unexpected = 0
   local qc = string.format(QC, 36000)
   local mat = '{"model":"matrices","mass":%s,"free_stiffness":[[2,-1],' ..
      '[-1,2]],"sensor":[[1,0]],"contact_stiffness":[[1]],' ..
      '"contact_positions":[0]}'
   fixed.malformed = post('{"vehicle":' .. qc .. ',' .. ROAD)
   fixed.route = wrk.format("GET", "/no-such-route")
   fixed.method = wrk.format("GET", "/coefficients")
   fixed.media = post('{"vehicle":' .. qc .. ',' .. ROAD .. '"speed":20}', TEXT)
   fixed.unknown = post('{"vehicle_id":"' .. string.rep("0", 64) .. '",' ..
      ROAD .. '"speed":20}')
   fixed.symmetric = post('{"vehicle":' ..
      string.format(mat, "[[1,2],[3,1]]") .. ',' .. ROAD .. '"speed":20}')
   fixed.mass = post('{"vehicle":' ..
      string.format(mat, "[[1,0],[0,-1]]") .. ',' .. ROAD .. '"speed":20}')
   fixed.mechanism = post('{"vehicle":{"model":"rigid_body","mass":36000,' ..
      '"pitch_inertia":144000,"axles":[{"position":1.5,"unsprung_mass":' ..
      '2000,"suspension_stiffness":4e6,"tire_stiffness":1.2e7}]},' ..
      ROAD .. '"speed":10}')
   fixed.speed = post('{"vehicle":' .. qc .. ',' .. ROAD .. '"speed":-20}')
   fixed.limit = post('{"vehicle":' .. qc .. ',' .. ROAD .. '"speed":20,' ..
      '"curves":{"speed":{"min":1,"max":2,"points":200000}}}')
end

local function axle(position)
   return string.format('{"position":%.6f,"unsprung_mass":%.3f,' ..
      '"suspension_stiffness":%.1f,"tire_stiffness":%.1f}', position,
      1000 + 2000 * math.random(), 2e6 + 4e6 * math.random(),
      8e6 + 8e6 * math.random())
end

local function random_vehicle()
   local n = math.random(2, 4)
   local axles = {}
   for i = 1, n do
      -- Spread from +3 m to -6 m, jittered so that every vehicle differs.
      axles[i] = axle(3 - 9 * (i - 1) / (n - 1) + 0.1 * math.random())
   end
   return string.format('{"model":"rigid_body","mass":%.3f,' ..
      '"pitch_inertia":%.3f,"axles":[%s]}', 20000 + 20000 * math.random(),
      1e5 + 1e5 * math.random(), table.concat(axles, ","))
end

function request()
   local r = math.random(1000)
   local kind
   for _, c in ipairs(cumulative) do
      if r <= c[1] then
         kind = c[2]
         break
      end
   end
   sent[kind] = sent[kind] + 1
   if kind == "miss" then
      return post('{"vehicle":' .. random_vehicle() .. ',' .. ROAD ..
         string.format('"speed":%.3f}', 5 + 30 * math.random()))
   elseif kind == "hot" or kind == "curves" then
      local v = string.format(QC, 30000 + 1000 * math.random(8))
      local curves = ""
      if kind == "curves" then
         curves = ',"curves":{"b_over_v":{"min":0.005,"max":1,' ..
            '"points":1000},"speed":{"min":2,"max":40,"points":1000}}'
      end
      return post('{"vehicle":' .. v .. ',' .. ROAD .. '"speed":20' ..
         curves .. '}')
   end
   return fixed[kind]
end

function response(code, headers, body)
   local key
   if code == 200 then
      if body:find('"coefficients_vs_speed"', 1, true) and
         body:sub(-1) == "}" then
         key = "200 curves"
      elseif body:find('"cache":"hit"', 1, true) then
         key = "200 hit"
      elseif body:find('"cache":"miss"', 1, true) then
         -- A hot car evicted since it was last asked for misses too.
         key = body:find('"dofs":2,', 1, true) and "200 hit" or "200 miss"
      end
   else
      local t = body:match('"type":"/problems/([%w-]+)"')
      if t then
         key = code .. " " .. t
      end
   end
   local kind = key and CLASS[key] or "unexpected"
   got[kind] = got[kind] + 1
   local s = tostring(code)
   status[s] = (status[s] or 0) + 1
end

function done(summary, latency, requests)
   report_done(summary, latency, requests)
   local S, G, T = {}, {}, {}
   for _, t in ipairs(threads) do
      for k, v in pairs(t:get("sent")) do S[k] = (S[k] or 0) + v end
      for k, v in pairs(t:get("got")) do G[k] = (G[k] or 0) + v end
      for k, v in pairs(t:get("status")) do T[k] = (T[k] or 0) + v end
   end
   local function obj(t)
      local parts = {}
      for k, v in pairs(t) do
         table.insert(parts, string.format('"%s":%d', k, v))
      end
      table.sort(parts)
      return "{" .. table.concat(parts, ",") .. "}"
   end
   io.write('@@soak {"sent":' .. obj(S) .. ',"got":' .. obj(G) ..
      ',"status":' .. obj(T) .. '}\n')
end
