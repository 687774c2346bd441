# Fill the `expected` outputs of a flyonic-cases file with the original Julia Flyonic.
#
#   julia --project=julia julia/record.jl IN OUT [--flyonic PATH] [--keep-going] [--fill-missing]
#                                                 [--only-comparable]
#
# IN is a case file (usually input-only, e.g. validation/inputs/random.json); OUT receives the same
# document with `expected` filled for every case and `source` set to the Julia version and the
# checkout's commit. PATH is the root of a rl-min-time-flight clone (default: $FLYONIC_DIR).
#
# Without --keep-going the first case that cannot be evaluated aborts the run and OUT is not
# written. With it, such cases are reported on stderr ("skipped (not recorded): <id>: <why>") and
# kept in OUT without `expected`. Non-finite outputs are written as "NaN", "inf", "-inf"
# (docs/cases.md). --fill-missing evaluates only the cases that have no `expected` yet (absent or
# `null`), so a second pass with another
# checkout (e.g. one with gravity switched on in src/RigidBodies.jl) can complete a file:
#
#   julia --project=julia julia/record.jl in.json out.json --flyonic A --keep-going
#   julia --project=julia julia/record.jl out.json out.json --flyonic B --keep-going --fill-missing
#
# `source` then names both checkouts.
#
# --only-comparable leaves out of OUT the cases the checkout cannot evaluate because it hard-codes
# something else (the harness's "not comparable: ..." errors: gravity in src/RigidBodies.jl, the
# thrust coefficients, a parameter set it lacks), listed on stderr as "left out (not comparable)".
# A file drawn with both gravity settings (`flyonic parity --write-inputs both.json --gravity
# mixed`) then records from a checkout with gravity off and from one with gravity on alike.
#
# OUT is written atomically (temporary file + rename). Exit status: 0 every case of OUT has
# `expected`, 1 some do not (--keep-going) or OUT has no case at all (every one left out), 2 error
# (nothing written).

using FlyonicHarness
import JSON
using OrderedCollections: OrderedDict

const USAGE = "usage: julia --project=julia julia/record.jl IN OUT [--flyonic PATH] [--keep-going] [--fill-missing] [--only-comparable]"

function parse_args(args::Vector{String})
    positional = String[]
    flyonic = get(ENV, "FLYONIC_DIR", "")
    keep_going = false
    fill_missing = false
    only_comparable = false
    i = 1
    while i <= length(args)
        arg = args[i]
        if arg == "--flyonic"
            i < length(args) || error("--flyonic needs a path\n$USAGE")
            flyonic = args[i + 1]
            i += 2
            continue
        elseif startswith(arg, "--flyonic=")
            flyonic = split(arg, "="; limit = 2)[2]
        elseif arg == "--keep-going"
            keep_going = true
        elseif arg == "--fill-missing"
            fill_missing = true
        elseif arg == "--only-comparable"
            only_comparable = true
        elseif startswith(arg, "--")
            error("unknown option $arg\n$USAGE")
        else
            push!(positional, arg)
        end
        i += 1
    end
    length(positional) == 2 || error("expected IN and OUT\n$USAGE")
    isempty(flyonic) && error("no Flyonic checkout: pass --flyonic PATH or set FLYONIC_DIR\n$USAGE")
    return (input = positional[1], output = positional[2], flyonic = String(flyonic),
            keep_going = keep_going, fill_missing = fill_missing, only_comparable = only_comparable)
end

"A case has `expected` unless the key is absent or `null` (JSON.jl parses `null` as `nothing`)."
has_expected(case::AbstractDict) = get(case, "expected", nothing) !== nothing

"Write `doc` as indented JSON to a temporary file next to `path`, then rename it over `path`."
function write_json_atomically(path::AbstractString, doc)
    tmp, io = mktemp(dirname(abspath(path)))
    try
        JSON.print(io, doc, 2)
        println(io)
        close(io)
        chmod(tmp, 0o644)
        mv(tmp, path; force = true)
    catch
        close(io)
        rm(tmp; force = true)
        rethrow()
    end
    return nothing
end

function main(args::Vector{String})
    opts = parse_args(args)
    doc = JSON.parse(read(opts.input, String); dicttype = OrderedDict{String,Any})
    doc isa AbstractDict && get(doc, "format", nothing) == "flyonic-cases" ||
        error("$(opts.input): not a flyonic-cases document (\"format\" must be \"flyonic-cases\")")
    get(doc, "version", nothing) == 1 ||
        error("$(opts.input): unsupported version $(repr(get(doc, "version", nothing))) (expected 1)")
    cases = get(doc, "cases", nothing)
    cases isa AbstractVector || error("$(opts.input): \"cases\" must be an array")
    for (i, case) in enumerate(cases)
        case isa AbstractDict || error("$(opts.input): cases[$i] is not an object")
    end
    had_expected = any(has_expected, cases)

    source = load_flyonic!(opts.flyonic)
    println(stderr, "recording with ", source)

    recorded = 0
    kept = empty(cases)
    for case in cases
        if !(opts.fill_missing && has_expected(case))
            try
                case["expected"] = evaluate_case(case)
                recorded += 1
            catch err
                err isa ErrorException || rethrow()
                if opts.only_comparable && occursin("not comparable:", err.msg)
                    println(stderr, "left out (not comparable): ", err.msg)
                    continue
                end
                opts.keep_going || rethrow()
                delete!(case, "expected")
                println(stderr, "skipped (not recorded): ", err.msg)
            end
        end
        push!(kept, case)
    end
    doc["cases"] = kept

    old_source = get(doc, "source", nothing)
    if opts.fill_missing && had_expected && old_source isa AbstractString && !isempty(old_source)
        recorded > 0 && !occursin(source, old_source) && (doc["source"] = "$old_source; $source")
    else
        doc["source"] = source
    end
    write_json_atomically(opts.output, doc)
    missing_count = count(!has_expected, kept)
    println(stderr, "recorded $recorded cases; $(length(kept) - missing_count) of $(length(kept)) " *
                    "have expected outputs ($(length(cases) - length(kept)) left out); wrote $(opts.output)")
    isempty(kept) && println(stderr, "record.jl: no case left to record: the checkout could evaluate none")
    return missing_count == 0 && !isempty(kept) ? 0 : 1
end

if abspath(PROGRAM_FILE) == @__FILE__
    status = try
        main(ARGS)
    catch err
        err isa InterruptException && rethrow()
        println(stderr, "record.jl: ", err isa ErrorException ? err.msg : sprint(showerror, err))
        2
    end
    exit(status)
end
