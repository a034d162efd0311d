-- Each thread (one connection each: run with -t N -c N) loops: create a session, add a
-- reading set, submit it. Every request counts; a failed step starts the loop again.
local token = os.getenv("BENCH_TOKEN")
local session_body = string.format(
  '{"camera_id": %s, "method": "superposition", "instrument_id": %s, "specification_id": %s}',
  os.getenv("BENCH_CAMERA"), os.getenv("BENCH_INSTRUMENT"), os.getenv("BENCH_SPEC"))
local set_body = '{"orientation": "W", "unit": "div", "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 10.40}}'
local headers = {["Content-Type"] = "application/json", ["Authorization"] = "Bearer " .. token}
local step = 0
local session = nil
failures = ""

local threads = {}
function setup(thread)
  table.insert(threads, thread)
end

request = function()
  if step == 0 or session == nil then
    return wrk.format("POST", "/api/v1/sessions", headers, session_body)
  elseif step == 1 then
    return wrk.format("POST", "/api/v1/sessions/" .. session .. "/reading-sets", headers, set_body)
  end
  return wrk.format("POST", "/api/v1/sessions/" .. session .. "/submit", headers, "{}")
end

response = function(status, response_headers, body)
  if status >= 300 then
    failures = failures .. status .. " step " .. step .. ": " .. string.sub(body, 1, 160) .. "\n"
    step = 0
    session = nil
    return
  end
  if step == 0 then
    session = string.match(body, '"id":(%d+)')
    step = 1
  elseif step == 1 then
    step = 2
  else
    step = 0
  end
end

function done(summary, latency, requests)
  for _, thread in ipairs(threads) do
    local failed = thread:get("failures")
    if failed ~= "" then
      io.write(failed)
    end
  end
end
