-- wrk script: POST the file named by the INSPECT_BODY environment variable
-- as a raw BVH body (scripts/inspect-throughput.sh).
local f = assert(io.open(os.getenv("INSPECT_BODY"), "rb"))
wrk.method = "POST"
wrk.body = f:read("*a")
f:close()
wrk.headers["Content-Type"] = "text/plain"
