% 11: results in Octave (or MATLAB): a run's time history by channel name, a frequency
% response with its state space rebuilt as ss(A, B, C, D), and a suite's results by column,
% each from one load() of the .mat that `--format mat` writes.
%   octave-cli 11_octave_loads_results.m DIR   (11_octave_loads_results.sh makes DIR)
% In MATLAB drop the char() calls: Octave reads v7.3 text as uint16 codes.
% Checks: H from the state space is the file's H (1e-8 of its size), and FFC tracks better
% than TVC alone at every force sensor error gamma of the suite (0-15 %).
dir = argv(){1};
pkg load control

% 1. A time history: a column by its channel name.
run = load(fullfile(dir, "run", "simulate.mat"));
names = strtrim(cellstr(char(run.channels)));
col = @(name) run.data(:, strcmp(names, name));
t = col("t_s");
a = col("table1.acceleration_m_s2");
r = col("table1.reference_acceleration_m_s2");
printf("run: %d samples of %d channels, %.1f s; table 1 peak %.3f m/s^2 (reference %.3f)\n", rows(run.data),
       numel(names), t(end), max(abs(a)), max(abs(r)));
j2 = run.metrics.tables.acceleration.nrms_error_percent_J2;
printf("     J2 per table from metrics.json: %s %%\n", mat2str(j2', 4));

% 2. A frequency response and the state space that rebuilds it.
fr = load(fullfile(dir, "freq", "frequency_response.mat"));
sys = ss(fr.A, fr.B, fr.C, fr.D);
outputs = strtrim(cellstr(char(fr.outputs)));
y = [find(strcmp(outputs, "table1.acceleration")), find(strcmp(outputs, "table2.acceleration"))];
k = round(rows(fr.f_hz) / 2);
G = freqresp(sys(y, :), 2 * pi * fr.f_hz(k));
printf("freq: %d states; at %.2f Hz |H12| = %.4f from the file, %.4f from ss(A, B, C, D)\n", rows(fr.A), fr.f_hz(k),
       abs(fr.H(k, 2)), abs(G(1, 2)));
ok = abs(G(1, 2) - fr.H(k, 2)) < 1e-8 * max(abs(fr.H(:)));

% 3. A suite's results by column.
s = load(fullfile(dir, "bench", "results.mat")).results;
comp = strtrim(cellstr(char(s.compensator)));
ffc = strcmp(comp, "ffc");
tvc = strcmp(comp, "tvc");
[gamma, order] = sort(s.gamma_pct(ffc));
j2_ffc = s.j2_nrms_pct(ffc)(order);
j2_tvc = s.j2_nrms_pct(tvc);
printf("suite: %d rows; TVC alone J2 %.2f %%; FFC's J2 against gamma:", numel(comp), j2_tvc(1));
printf(" %g %% -> %.2f %%;", [gamma'; j2_ffc']);
printf("\n");
ok = ok && all(j2_ffc < min(j2_tvc));
if (!ok)
  printf("example 11: FAILED\n");
  exit(1);
end
printf("example 11: ok\n");
