-- wrk script for scripts/load.sh: POSTs the bodies in a folder in turn and
-- counts statuses. Arguments (after --): the endpoint label, the request
-- path, the content type, the folder of bodies (files 1.body .. N.body).
-- done() prints one `RESULT` line that load.sh parses.

local threads = {}

function setup(thread)
    table.insert(threads, thread)
end

function init(args)
    label, path, content_type, folder = args[1], args[2], args[3], args[4]
    bodies = {}
    local i = 1
    while true do
        local f = io.open(folder .. "/" .. i .. ".body", "rb")
        if not f then break end
        bodies[i] = f:read("*a")
        f:close()
        i = i + 1
    end
    if #bodies == 0 then
        error("no bodies in " .. folder)
    end
    next_body = math.random(#bodies)
    statuses = {}
end

function request()
    next_body = next_body % #bodies + 1
    return wrk.format("POST", path, { ["Content-Type"] = content_type }, bodies[next_body])
end

function response(status, headers, body)
    statuses[status] = (statuses[status] or 0) + 1
end

function done(summary, latency, requests)
    local counts = {}
    local label
    for _, thread in ipairs(threads) do
        label = thread:get("label")
        local s = thread:get("statuses")
        for status, n in pairs(s) do
            counts[status] = (counts[status] or 0) + n
        end
    end
    local parts = {}
    for status, n in pairs(counts) do
        table.insert(parts, status .. ":" .. n)
    end
    table.sort(parts)
    local e = summary.errors
    io.write(string.format(
        "RESULT %s requests=%d duration_s=%.2f p50_ms=%.1f p90_ms=%.1f p99_ms=%.1f max_ms=%.1f " ..
        "errors=connect:%d,read:%d,write:%d,timeout:%d statuses=%s\n",
        label, summary.requests, summary.duration / 1e6,
        latency:percentile(50) / 1e3, latency:percentile(90) / 1e3,
        latency:percentile(99) / 1e3, latency.max / 1e3,
        e.connect, e.read, e.write, e.timeout, table.concat(parts, ",")))
end
