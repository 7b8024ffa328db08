-- post.lua: POST one fixed JSON body (a file) on every request.
--   wrk -s bench/post.lua URL -- BODY_FILE
local dir = debug.getinfo(1, "S").source:match("^@(.*/)") or "./"
dofile(dir .. "report.lua")

function init(args)
   local f = assert(io.open(args[1], "rb"), "cannot open " .. tostring(args[1]))
   wrk.method = "POST"
   wrk.body = f:read("*a")
   f:close()
   wrk.headers["Content-Type"] = "application/json"
end
