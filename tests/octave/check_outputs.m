% The Octave client of `--format mat` (tests/octave_client.sh runs it): loads each .mat the
% CLI wrote into DIR, and the state-space JSON, and holds them to the CSVs beside them.
%   octave-cli tests/octave/check_outputs.m DIR
% Exits non-zero, naming the check, at the first that fails. Checks:
%   - simulate.mat: `data` equals time_history.csv to the CSV's last printed digit, its
%     `channels` are the header, its `units` each name's, its metrics metrics.json's;
%   - frequency_response.mat: `f_hz` and `H` equal the CSV bit for bit (written shortest
%     round-trip); A, B, C, D equal the state-space JSON's; ss(A, B, C, D) rebuilt with
%     octave-control gives, through freqresp, H at a few of the grid's frequencies (1e-9);
%   - identify.mat: the fit's parameters and standard errors equal fit.json's;
%   - iterate.mat, tune.mat: the drive and the trajectory equal their CSVs to the last digit;
%   - results.mat: every column of results.csv, numbers to the last digit (empty NaN) and
%     texts as they are.
1;

function fail(varargin)
  fprintf(2, "octave client: FAILED: %s\n", sprintf(varargin{:}));
  exit(1);
end

function t = text_of(v)
  % Octave's loader reads MATLAB v7.3 char as its uint16 codes
  t = char(v);
end

function names = rows_of(v)
  names = strtrim(cellstr(text_of(v)))';
end

% A CSV's header and its fields (a row of the file a row of the cell), quoted fields unquoted.
function [header, fields] = read_csv(file)
  lines = strsplit(fileread(file), "\n");
  lines = lines(!cellfun("isempty", lines));
  header = split_line(lines{1});
  body = lines(2:end);
  if (!any(cellfun(@(l) any(l == '"'), body)))
    fields = reshape(strsplit(strjoin(body, ","), ",", "CollapseDelimiters", false), numel(header), numel(body))';
  else
    fields = cell(numel(body), numel(header));
    for r = 1:numel(body)
      fields(r, :) = split_line(body{r});
    end
  end
end

function f = split_line(line)
  f = {};
  k = 1;
  n = numel(line);
  while (k <= n + 1)
    if (k <= n && line(k) == '"')
      s = "";
      k = k + 1;
      while (k <= n)
        if (line(k) == '"' && k < n && line(k + 1) == '"')
          s(end + 1) = '"';
          k = k + 2;
        elseif (line(k) == '"')
          k = k + 1;
          break;
        else
          s(end + 1) = line(k);
          k = k + 1;
        end
      end
      f{end + 1} = s;
      k = k + 1;  % the comma
    else
      c = find(line(k:end) == ',', 1);
      if (isempty(c))
        f{end + 1} = line(k:end);
        break;
      end
      f{end + 1} = line(k:k + c - 2);
      k = k + c;
    end
  end
end

% Values equal to CSV fields to the field's last printed digit: each value printed with as
% many significant digits as its field has reads back as the field does.
function check_digits(what, values, fields, quiet = false)
  if (!isequal(size(values), size(fields)))
    fail("%s: %s values against %s CSV fields", what, mat2str(size(values)), mat2str(size(fields)));
  end
  if (isempty(values))
    return;
  end
  m = regexprep(fields(:), '[eE].*$', '');
  m = regexprep(m, '[-+.]', '');
  m = regexprep(m, '^0+', '');
  digits = max(cellfun("length", m), 1);
  printed = sscanf(sprintf("%.*g\n", [digits'; values(:)']), "%f");
  expected = str2double(fields(:));
  bad = find(!(printed == expected | (isnan(printed) & isnan(expected))), 1);
  if (!isempty(bad))
    fail("%s: value %d is %.17g, printed %.17g, but the CSV has '%s'", what, bad, values(bad), printed(bad), fields{bad});
  end
  if (!quiet)
    printf("octave client: %s: %d values equal the CSV to its last digit\n", what, numel(values));
  end
end

function check_table(what, file, mat, csv)
  [header, fields] = read_csv(csv);
  if (!isequal(rows_of(mat.channels), header))
    fail("%s: channels are not %s's header", what, csv);
  end
  check_digits(what, mat.data, fields);
end

dir = argv(){1};

% simulate
s = load(fullfile(dir, "sim", "simulate.mat"));
check_table("simulate.mat data", "", s, fullfile(dir, "sim", "time_history.csv"));
units = rows_of(s.units);
channels = rows_of(s.channels);
if (!strcmp(units{1}, "s") || !strcmp(units{find(strcmp(channels, "table1.acceleration_m_s2"))}, "m/s^2"))
  fail("simulate.mat: units are not the channels'");
end
m = jsondecode(fileread(fullfile(dir, "sim", "metrics.json")));
j2 = arrayfun(@(t) t.acceleration.nrms_error_percent_J2, m.tables);
if (!isequal(s.metrics.tables.acceleration.nrms_error_percent_J2, j2(:)))
  fail("simulate.mat: metrics' J2 is not metrics.json's");
end
printf("octave client: simulate.mat metrics: J2 = %s %% as metrics.json\n", mat2str(j2', 6));

% freq
f = load(fullfile(dir, "fr", "frequency_response.mat"));
csv = dlmread(fullfile(dir, "fr", "frequency_response.csv"), ",", 1, 0);
if (!isequal(f.f_hz, csv(:, 1)) || !isequal(f.H, csv(:, 2:2:end) + 1i * csv(:, 3:2:end)))
  fail("frequency_response.mat: f_hz or H differ from the CSV");
end
printf("octave client: frequency_response.mat: %d x %d H equals the CSV bit for bit\n", rows(f.H), columns(f.H));
js = jsondecode(fileread(fullfile(dir, "ss.json")));
% Octave's jsondecode (RapidJSON without its full-precision flag) reads some decimals one
% unit in the last place from the nearest double (-1883358018.7787406 in the default loop's
% A reads as ...409): the JSON's are held to 2 units in the last place of each entry.
for name = {"A", "B", "C", "D"}
  a = f.(name{1});
  b = js.(name{1});
  if (!isequal(size(a), size(b)) || any(abs(a(:) - b(:)) > 2 * eps(abs(a(:)))))
    fail("frequency_response.mat: %s differs from the state-space JSON's", name{1});
  end
end
if (!isequal(rows_of(f.outputs), {js.outputs.name}) || !isequal(rows_of(f.output_units), {js.outputs.unit}) ||
    !isequal(rows_of(f.inputs), {js.inputs.name}) || !isequal(rows_of(f.states), {js.states.name}))
  fail("frequency_response.mat: names differ from the state-space JSON's");
end
pkg load control
sys = ss(js.A, js.B, js.C, js.D);
outputs = rows_of(f.outputs);
acc = [find(strcmp(outputs, "table1.acceleration")), find(strcmp(outputs, "table2.acceleration"))];
if (numel(acc) != 2)
  fail("frequency_response.mat: no table1/2.acceleration outputs");
end
pick = round(linspace(1, rows(f.H), 7));
G = freqresp(sys, 2 * pi * f.f_hz(pick));
worst = 0;
for k = 1:numel(pick)
  for i = 1:2
    for j = 1:2
      worst = max(worst, abs(G(acc(i), j, k) - f.H(pick(k), 2 * (i - 1) + j)));
    end
  end
end
scale = max(abs(f.H(:)));
if (!(worst <= 1e-9 * scale))
  fail("ss(A, B, C, D): freqresp is %.3g from the CSV's H (of size %.3g)", worst, scale);
end
printf("octave client: ss(A, B, C, D) from the JSON: freqresp within %.2g of H (size %.3g) at %d frequencies\n",
       worst, scale, numel(pick));

% identify
id = load(fullfile(dir, "id", "identify.mat"));
fit = jsondecode(fileread(fullfile(dir, "id", "fit.json")));
if (!isequal(id.fit.parameters.value, [fit.parameters.value]') || !isequal(id.fit.parameters.std, [fit.parameters.std]') ||
    !isequal(rows_of(id.fit.parameters.name), {fit.parameters.name}) || id.fit.gain != fit.gain)
  fail("identify.mat: the parameters differ from fit.json's");
end
printf("octave client: identify.mat: %d parameters with their standard errors as fit.json\n", numel(fit.parameters));

% iterate and tune
it = load(fullfile(dir, "it", "iterate.mat"));
check_table("iterate.mat drive", "", it, fullfile(dir, "it", "drive.csv"));
itj = jsondecode(fileread(fullfile(dir, "it", "iterate.json")));
if (it.iterate.beta != itj.beta)
  fail("iterate.mat: beta differs from iterate.json's");
end
tu = load(fullfile(dir, "tu", "tune.mat"));
check_table("tune.mat trajectory", "", tu, fullfile(dir, "tu", "trajectory.csv"));

% bench
r = load(fullfile(dir, "be", "results.mat"));
[header, fields] = read_csv(fullfile(dir, "be", "results.csv"));
for c = 1:numel(header)
  name = regexprep(header{c}, '[^A-Za-z0-9_]', '_');
  v = r.results.(name);
  if (isnumeric(v) && !isinteger(v))
    col = fields(:, c);
    empty = cellfun("isempty", col);
    if (any(!isnan(v(empty))))
      fail("results.mat: %s: an empty field is not NaN", header{c});
    end
    check_digits(["results.mat " header{c}], v(!empty), col(!empty), true);
  elseif (!isequal(rows_of(v), strtrim(fields(:, c))'))
    fail("results.mat: %s: its texts differ from the CSV's", header{c});
  end
end
printf("octave client: results.mat: %d columns of %d rows as results.csv\n", numel(header), rows(fields));
printf("octave client: ok\n");
